#pragma once
// Synchronous trajectories for a holonomic vehicle: translation along a path
// (one straight line, or lines with blend arcs through via points) and heading,
// both starting together and arriving together at rest.
//
//   auto traj = plan_trajectory({.from = a, .to = b, .limits = lim});
//   if (!traj) report(traj.error());
//   TrajectoryState s = traj->at(t);      // any t, clamped to [0, duration]
//
// Point-to-point: the translation is one 1-D profile on the line length, so
// the path is exactly straight; the heading turns the shortest way. The
// slower of the two keeps its time-optimal profile, the faster one is
// stretched to the same duration (same acceleration, lower cruise speed).
//
// Via points: corners are replaced by tangent arcs (blend radius), the vehicle
// runs through each arc at constant speed <= sqrt(a * R) so the centripetal
// acceleration stays <= a, and the speeds at the arcs are the largest that a
// forward/backward pass over the lines allows — the time-optimal speed profile
// for this path under these constraints. Heading: one rest-to-rest turn from
// the start heading to the goal heading, synchronised with the translation
// (the vehicle is holonomic, so the heading need not follow the path).

#include <vector>

#include "core/pose2.hpp"
#include "core/result.hpp"
#include "core/twist2.hpp"
#include "trajectory/limits.hpp"
#include "trajectory/motion_profile.hpp"
#include "trajectory/path.hpp"

namespace mecanum {

/// World-frame state of the reference at one instant.
struct TrajectoryState {
  Pose2 pose;                  ///< phi is unwrapped along the motion (continuous)
  Twist2 velocity;             ///< mm/s, rad/s
  Twist2 acceleration;         ///< mm/s^2, rad/s^2
  double path_position = 0.0;  ///< arc length travelled, mm
};

struct TrajectoryRequest {
  Pose2 from;
  std::vector<Vec2> via;  ///< optional via points (x, y); heading is free there
  Pose2 to;
  Limits limits;
  double blend_radius = 100.0;   ///< mm, corner arcs at via points (0 = stop at each)
  double blend_tolerance = 0.0;  ///< mm, > 0: no blend passes its corner farther than this
};

class Trajectory {
 public:
  [[nodiscard]] double duration() const { return duration_; }
  [[nodiscard]] TrajectoryState at(double t) const;
  [[nodiscard]] const Path& path() const { return path_; }
  /// Time-optimal durations of translation and rotation alone (before synchronisation).
  [[nodiscard]] double translation_optimum() const { return t_translation_; }
  [[nodiscard]] double rotation_optimum() const { return t_rotation_; }
  [[nodiscard]] const MotionProfile& path_profile() const { return s_; }
  [[nodiscard]] const MotionProfile& heading_profile() const { return heading_; }

 private:
  friend Result<Trajectory> plan_trajectory(const TrajectoryRequest& request);
  Path path_;
  MotionProfile s_;        ///< arc length over time
  MotionProfile heading_;  ///< heading change over time
  double phi0_ = 0.0;
  double duration_ = 0.0;
  double t_translation_ = 0.0, t_rotation_ = 0.0;
};

/// The one entry point: a synchronised, time-optimal trajectory for the request.
Result<Trajectory> plan_trajectory(const TrajectoryRequest& request);

}  // namespace mecanum
