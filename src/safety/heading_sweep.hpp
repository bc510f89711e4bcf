#pragma once
// Looking into the blind sectors while driving (docs/safety.md "Blind
// sectors"): the four 30 deg cones leave 60 deg gaps, and a person on a
// collision course keeps a constant bearing, atan(u / v) off the direction of
// travel (u its speed across, v the vehicle's) - for a walker crossing a
// 200 mm/s path at 0.25-0.75 m/s, 51-75 deg: in the gap between the front and
// the side cone, never seen. A Mecanum vehicle turns independently of its
// translation, so the reference heading swings around the planned one while
// the vehicle drives: the cones sweep across the gaps. The swing grows with the
// path speed (none at rest, so a stop, the goal and docking keep the planned
// heading exactly), phase from the service clock (continuous across replans
// and stops: the speed is continuous).
//
//   psi(t) = min(1, v / v_full) * (C + A * sin(2 pi t / P))
//
// C = 0 while every sensor sees. A dead sensor leaves its side unseen (the left
// one: 45-135 deg, where a person crossing from the left comes from), so the
// swing then turns towards it (choose_sweep): the neighbours' cones cover it.
//
// A standing object beside the way ahead, from which a person may step out onto a
// collision course (whose constant bearing the swing sees only half the time), is
// watched instead: the swing blends into a held turn that keeps the side cone on
// those bearings and the front cone on the travel (attention_offset, Attention).
//
// A dead sensor where the vehicle goes (the front one, driving forward) is no
// gap a swing can cover: the whole heading turns instead (HeadingTurn, at any
// speed, turned at rest before the plan starts), so that a sensor that sees
// looks where the vehicle goes - turned by pi, the rear one.
//
// Pure: time, the reference state and the schedule of shapes are arguments.

#include <cstddef>
#include <optional>
#include <vector>

#include "kinematics/mecanum.hpp"
#include "safety/obstacle_layer.hpp"
#include "safety/sonar.hpp"
#include "trajectory/limits.hpp"
#include "trajectory/motion_profile.hpp"
#include "trajectory/trajectory.hpp"

namespace mecanum::safety {

/// One swing: its centre C (rad off the planned heading, at full speed) and
/// amplitude A (rad); the period is the config's.
struct SweepShape {
  double centre = 0;
  double amplitude = 0;
  constexpr bool operator==(const SweepShape&) const = default;
};

struct HeadingSweepConfig {
  /// rad: half the gap (60 deg) - the cones' edges then reach across it (front
  /// cone +-45 deg, side cones 45-135 deg over one period).
  double amplitude = 0.5236;
  /// s per swing: peak omega A 2 pi / P = 1.1 rad/s and alpha A (2 pi / P)^2
  /// = 2.3 rad/s^2, within the shipped scenes' limits (3 rad/s, 2.5 rad/s^2); a
  /// bearing in a gap stays in a cone's view about 1 s of every 3.
  double period = 3.0;
  /// mm/s: full swing from this path speed on (slower: proportionally less).
  double full_speed = 150.0;
  /// mm: no swing this near the goal (docking starts on the planned heading),
  /// fading out over fade_distance before that (~1.5 s at 200 mm/s).
  double settle_distance = 100.0;
  double fade_distance = 300.0;
  bool enabled = true;
  /// With a sensor that does not see: the swing turns towards its side
  /// (choose_sweep) and reaches farther, up to 45 deg either side of its centre
  /// (the scene's rotation limits may leave less: 31 deg at 2.5 rad/s^2), so
  /// that the neighbours' cones cover the dead one's quarter. A plan from rest whose
  /// way needs a sensor that does not see turns the whole heading first
  /// (HeadingTurn, the engine's turn_towards_a_seeing_sonar). Off: the fail-safe
  /// layer alone (such a way is not taken; blocked).
  bool follow_dead_sensors = true;
  double degraded_amplitude = 0.7854;
  /// s over which the swing blends from one shape into the next (smootherstep:
  /// at most 0.65 rad/s and 0.67 rad/s^2 more for a 60 deg move of the centre).
  double change_time = 3.0;
  /// Attention (attention_offset): a standing object beside the way ahead, on the
  /// bearings a person stepping out of it onto a collision course keeps (off the
  /// direction of travel: atan(u / v) = 56-79 deg for 0.3-1.0 m/s against 200 mm/s), is
  /// watched by the side cone instead of swept past: the swing stops, the heading holds
  /// turned by attention_angle so that the side cone's axis comes that much nearer the
  /// travel (it covers 64-94 deg) while the front cone still sees the travel
  /// (attention_angle off its axis, inside its 15 deg half angle). A walker that starts
  /// from there on a collision course is then in view from its first step; swept, it
  /// could walk 1.85 s unseen (docs/safety.md "Attention").
  bool attention = true;
  double attention_angle = 0.192;   ///< rad (11 deg): the front cone's half angle less 4 deg
  double attention_range = 3000.0;  ///< mm from the vehicle's centre: the sonars' range
  /// rad off the travel: from where the watching cone (its axis 90 - 11 deg off the
  /// travel, half angle 15 deg) sees (64 deg; nearer the travel the swing covers better)
  double attention_band_min = 1.117;
  double attention_band_max = 1.745;  ///< rad (100 deg): until it is beside and behind
  /// s over which the heading blends between the swing and the held turn (smootherstep;
  /// one blend at a time). With the swing running, at worst 1.2 rad/s and 4.2 rad/s^2 in
  /// all: above a scene's alpha_max (2.5) for a moment at the worst phase, which the
  /// firmware's wheel ramp clips. A 3 s blend keeps 2.7 rad/s^2 but comes back to the
  /// swing too late for a walker that leaves the watched cone (an oblique one: 25 of 32
  /// runs hit, 0 of 32 with 1.5 s; docs/safety.md "Attention").
  double attention_blend = 1.5;
  /// s without such an object before the attention ends (points flicker as cones sweep).
  double attention_hold = 0.5;
  [[nodiscard]] SweepShape normal() const { return {0, amplitude}; }
};

/// A change of shape: from `from` to `to`, blended over change_time from `since` (s,
/// service clock). The default: the normal shape for ever.
struct SweepSchedule {
  std::optional<SweepShape> from, to;
  double since = -1e300;
};

/// A turn of the whole reference heading (rad off the planned one), at every
/// speed and at rest, unlike the swing: from `from` to `to`, starting at `since`
/// (s, service clock), its angle moving as `angle` (0 to to - from; make_turn: the
/// time-optimal rest-to-rest motion under the rotation limits). The engine starts a
/// plan once the way it drives is seen, so the vehicle turns mostly at rest. The
/// default: none.
struct HeadingTurn {
  double from = 0, to = 0;
  double since = -1e300;
  MotionProfile angle;  ///< empty: none (from == to)
  [[nodiscard]] double duration() const { return angle.duration(); }
  [[nodiscard]] double end() const { return since + duration(); }
};

/// The limits a turn of the heading runs at: the scene's rotation limits (jerk
/// included: trapezoidal without), omega no higher than what the wheels
/// (`wheels`' surface speed limit, `wheel_share` of it) give a rotation on the spot.
[[nodiscard]] AxisLimits turn_limits(const Limits& scene, const MecanumConfig& wheels,
                                     double wheel_share);

/// The turn from `from` to `to` starting at `since`: the time-optimal rest-to-rest
/// motion under `limits` (turn_limits; a turn by pi at the shipped limits and the kit's
/// wheels takes 2.47 s, at omega = alpha = 1 rad/s(^2) 4.1 s).
[[nodiscard]] HeadingTurn make_turn(double from, double to, double since, const AxisLimits& limits);

/// Attention on a standing object beside the way (HeadingSweepConfig::attention): the
/// heading held `offset` rad off the planned one (at full speed; scaled with the speed
/// and faded near the goal like the swing), blended in from `since` when `on`, out
/// from `since` when not. The default: none.
struct Attention {
  double offset = 0;
  bool on = false;
  double since = -1e300;
};

/// Where the attention looks: the heading's offset and the sensor that watches.
struct AttentionTarget {
  double offset = 0;        ///< rad off the planned heading (turn included), at full speed
  std::size_t watcher = 0;  ///< index into the sonars: the side one
  int side = 0;             ///< +1: the object is left of the travel, -1: right
};

/// The offset (rad off the planned heading, turn included) that points the side cone
/// at the nearest of `points` beside the way ahead (within attention_range, on a
/// bearing within the attention band of the direction of travel of `ref`): the side
/// cone's axis turned attention_angle towards the travel, the front one as far off it.
/// None at rest, when that needs a turn of more than the swing's amplitude (a diagonal
/// travel, which only the swing lets a cone see), or when either cone does not see. `turn`: the
/// heading turned by this much (HeadingTurn).
[[nodiscard]] std::optional<AttentionTarget> attention_offset(
    const HeadingSweepConfig& cfg, const TrajectoryState& ref, double turn,
    const std::vector<SonarView>& sonars, const std::vector<ObstaclePoint>& points);

/// The turn's angle at t and its rate and acceleration.
struct TurnState {
  double angle = 0, rate = 0, accel = 0;
};
[[nodiscard]] TurnState turn_at(const HeadingTurn& turn, double t);

/// The shape whose swing lets the cones that see (SonarView::sees) cover the most of
/// the bearings within +-100 deg of the direction of travel (where a person on a
/// collision course comes from), in 5 deg steps, with the amplitude the rotation
/// limits leave (as sweep_heading); of equal ones the centre nearest the planned
/// heading. Every sensor seeing: the normal shape. `turn`: the heading turned by
/// this much (HeadingTurn) - the cones' axes turn with it.
[[nodiscard]] SweepShape choose_sweep(const HeadingSweepConfig& cfg,
                                      const std::vector<SonarView>& sonars, double omega_max = 0,
                                      double alpha_max = 0, double turn = 0);

/// `ref` with the swing added to its heading (pose.phi, velocity.omega,
/// acceleration.omega) at service time t, in the shape `schedule` gives then. The
/// amplitude shrinks so that the swing alone needs at most half of `omega_max`
/// and 95 % of `alpha_max` (the scene's rotation limits; 0: unbounded); near
/// `goal` (the mission's) it fades out. `turn` is added at every speed (it does
/// not fade: the engine turns back at rest at the goal). `attention`: the swing blended
/// into a held offset and back (smootherstep over attention_blend).
[[nodiscard]] TrajectoryState sweep_heading(const HeadingSweepConfig& cfg, TrajectoryState ref,
                                            double t, double omega_max = 0, double alpha_max = 0,
                                            std::optional<Vec2> goal = std::nullopt,
                                            const SweepSchedule& schedule = {},
                                            const HeadingTurn& turn = {},
                                            const Attention& attention = {});

}  // namespace mecanum::safety
