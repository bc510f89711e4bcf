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
//   psi(t) = A * min(1, v / v_full) * sin(2 pi t / P)
//
// Pure: time and the reference state are arguments.

#include <optional>

#include "trajectory/trajectory.hpp"

namespace mecanum::safety {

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
};

/// `ref` with the swing added to its heading (pose.phi, velocity.omega,
/// acceleration.omega) at service time t. The amplitude shrinks so that the
/// swing alone needs at most half of `omega_max` and 95 % of `alpha_max` (the
/// scene's rotation limits; 0: unbounded); near `goal` (the mission's) it
/// fades out.
[[nodiscard]] TrajectoryState sweep_heading(const HeadingSweepConfig& cfg, TrajectoryState ref,
                                            double t, double omega_max = 0, double alpha_max = 0,
                                            std::optional<Vec2> goal = std::nullopt);

}  // namespace mecanum::safety
