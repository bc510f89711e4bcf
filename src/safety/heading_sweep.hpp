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
// A dead sensor where the vehicle goes (the front one, driving forward) is no
// gap a swing can cover: the whole heading turns instead (HeadingTurn, at any
// speed, turned at rest before the plan starts), so that a sensor that sees
// looks where the vehicle goes - turned by pi, the rear one.
//
// Pure: time, the reference state and the schedule of shapes are arguments.

#include <optional>
#include <vector>

#include "safety/sonar.hpp"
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
  [[nodiscard]] SweepShape normal() const { return {0, amplitude}; }
};

/// A change of shape: from `from` to `to`, blended over change_time from `since` (s,
/// service clock). The default: the normal shape for ever.
struct SweepSchedule {
  std::optional<SweepShape> from, to;
  double since = -1e300;
};

/// A turn of the whole reference heading (rad off the planned one), at every
/// speed and at rest, unlike the swing: from `from` to `to`, blended over
/// change_time from `since` (smootherstep; the engine starts a plan only once it
/// has settled, so the vehicle turns at rest). The default: none.
struct HeadingTurn {
  double from = 0, to = 0;
  double since = -1e300;
};

/// The turn's angle at t and its rate and acceleration.
struct TurnState {
  double angle = 0, rate = 0, accel = 0;
};
[[nodiscard]] TurnState turn_at(const HeadingSweepConfig& cfg, const HeadingTurn& turn, double t);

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
/// not fade: the engine turns back at rest at the goal).
[[nodiscard]] TrajectoryState sweep_heading(const HeadingSweepConfig& cfg, TrajectoryState ref,
                                            double t, double omega_max = 0, double alpha_max = 0,
                                            std::optional<Vec2> goal = std::nullopt,
                                            const SweepSchedule& schedule = {},
                                            const HeadingTurn& turn = {});

}  // namespace mecanum::safety
