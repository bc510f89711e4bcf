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
//
// Online (a moving start, docs/trajectory.md): with initial_velocity != 0 the
// path begins with a lead-in along the current direction of travel (brake to
// a turning speed, turn at constant speed, join the straight line to the
// first via point or the goal; with jerk limits and a target behind, possibly
// reversing through zero speed on the line of travel first, the acceleration
// staying at the limit), so the velocity is continuous at t = 0; the
// heading runs a time-optimal 1-D profile from (phi, omega) to rest at the
// goal heading. A part that starts moving runs time-optimally and holds its
// end state when it finishes first; a part that starts at rest is stretched
// to the common duration as before.
//
// Pause and resume: stop_at(t) brakes along the same geometry to rest;
// resume_along(traj, s, phi) continues from rest at arc length s to the end.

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
  /// World-frame velocity at t = 0 (vx, vy mm/s, omega rad/s); zero = start at
  /// rest (the behaviour without it). |v| and |omega| may exceed the limits by
  /// at most 1 % (braked down at the limits); more is an error.
  Twist2 initial_velocity{};
  /// World-frame acceleration at t = 0 (mm/s^2, rad/s^2). Used with jerk
  /// limits only: the tangential component (along initial_velocity) and
  /// alpha are matched, clipped to what the limits can absorb
  /// (consistent_acceleration); the normal component is not (the path starts
  /// with zero curvature). Ignored with trapezoidal limits and at zero speed.
  Twist2 initial_acceleration{};
  /// Optional speed cap (mm/s, > 0) per polyline segment from -> via... -> to;
  /// empty = none. Blends take the lower cap of their two segments; a moving
  /// start faster than the first cap is braked down on the lead-in.
  std::vector<double> segment_speed{};
  /// Optional bound (mm, >= 0) per via point of how far its corner's blend passes it, the
  /// lower of it and blend_tolerance holding (0: blend_tolerance alone); empty = none.
  std::vector<double> via_tolerance{};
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
  /// Arc length (mm) of the lead-in: where the path joins the straight segment
  /// toward the first via point (or the goal); 0 when starting at rest or
  /// straight ahead. The lead-in lies within this distance of the start, and
  /// path() beyond it is the polyline with its usual blends — so the geometry
  /// departs from the straight polyline by at most lead_in_length().
  [[nodiscard]] double lead_in_length() const { return lead_in_; }
  /// The goal pose, phi unwrapped as reached (for a stop trajectory: the
  /// goal of the trajectory it was cut from, which resume_along continues to).
  [[nodiscard]] const Pose2& goal() const { return goal_; }
  [[nodiscard]] const Limits& limits() const { return limits_; }

  /// Pause: from the state at time t (time origin moved to t: stop.at(0)
  /// equals at(t) in pose, velocity and path_position), decelerate along the
  /// same path() to rest as fast as the limits allow — tangential braking at
  /// a on lines, inside the friction circle on curves (trapezoidal); with
  /// jerk limits jerk-limited braking on lines and constant speed through
  /// curves. Where that would enter an element faster than this trajectory
  /// did, the stop follows this trajectory to the next line first (and at
  /// the latest rests where it rests: a cusp, a sharp corner, the goal — not
  /// a cusp it passes with nonzero acceleration, a reversal through zero
  /// speed, which it follows to the next line). The
  /// heading brakes to rest at alpha. path_position stays the arc length on
  /// path(); goal() stays this trajectory's goal (for resume_along).
  /// `brake_a` > limits().a brakes the translation harder (a protective stop,
  /// docs/safety.md; the jerk scaled alike: the same ramp time); the
  /// trajectory's limits stay the mission's.
  [[nodiscard]] Trajectory stop_at(double t, double brake_a = 0.0) const;

 private:
  friend Result<Trajectory> plan_trajectory(const TrajectoryRequest& request);
  friend Result<Trajectory> resume_along(const Trajectory& original, double s, double phi_now);
  Path path_;
  MotionProfile s_;        ///< arc length over time
  MotionProfile heading_;  ///< heading change over time
  double phi0_ = 0.0;
  double duration_ = 0.0;
  double t_translation_ = 0.0, t_rotation_ = 0.0;
  Twist2 v0_;  ///< exact velocity reported at t <= 0
  double lead_in_ = 0.0;
  Pose2 goal_;
  Limits limits_;
};

/// The one entry point: a synchronised, time-optimal trajectory for the request.
Result<Trajectory> plan_trajectory(const TrajectoryRequest& request);

/// Resume: from rest at arc length s (mm, in [0, path().length()]) of
/// original.path() to its end, on the same geometry and limits (segment caps
/// included); the heading turns from phi_now the short way to the goal
/// heading. path_position continues to count arc length on the same path.
/// Fails for s outside the path, a non-finite phi_now, or (jerk limits) s in
/// the middle of a curve, where a jerk-limited start from rest is impossible.
Result<Trajectory> resume_along(const Trajectory& original, double s, double phi_now);

}  // namespace mecanum
