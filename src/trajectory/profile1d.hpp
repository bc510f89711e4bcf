#pragma once
// Time-optimal 1-D profiles (trapezoidal, or 7-segment S-curve when the jerk
// limit is > 0). Pure functions: limits and boundary values in, profile out.
//
// Trapezoid: accelerate at a, cruise at v, decelerate at a; falls back to a
// triangle when the distance is too short to reach v.
// S-curve: every velocity change is a jerk-limited ramp (jerk +-j, plateau at
// +-a when the change is large enough), acceleration is zero at both ends.

#include "core/result.hpp"
#include "trajectory/limits.hpp"
#include "trajectory/motion_profile.hpp"

namespace mecanum {

/// Duration of the time-optimal rest-to-rest motion over |delta| (closed form).
double rest_to_rest_duration(double delta, const AxisLimits& lim);

/// Time-optimal rest-to-rest motion from 0 to delta (either sign).
MotionProfile rest_to_rest(double delta, const AxisLimits& lim);

/// Rest-to-rest motion from 0 to delta that takes exactly `duration`
/// (>= the optimum): same acceleration (and jerk), lower cruise speed, so both
/// axes of a synchronised move arrive together. Fails if duration < optimum.
Result<MotionProfile> rest_to_rest_in(double delta, double duration, const AxisLimits& lim);

/// Time-optimal motion over distance >= 0 from speed v0 to v1 (both in
/// [0, lim.v], acceleration zero at both ends). Fails with the reason when v1
/// cannot be reached from v0 within the distance.
Result<MotionProfile> time_optimal_profile(double distance, double v0, double v1,
                                           const AxisLimits& lim);

/// Duration of time_optimal_profile(distance, v0, v1, lim) without building
/// it (infinity where that fails): for candidate searches.
double time_optimal_duration(double distance, double v0, double v1, const AxisLimits& lim);

/// Time and distance of the fastest velocity change v0 -> v1 under lim.
double ramp_time(double v0, double v1, const AxisLimits& lim);
double ramp_distance(double v0, double v1, const AxisLimits& lim);

/// Highest speed reachable from v0 within `distance` (capped at lim.v).
double reachable_speed(double v0, double distance, const AxisLimits& lim);

// --- Motions from a moving state (online trajectories) -------------------
//
// A state (v0, a0) is consistent with the limits when a jerk-limited axis can
// bring its acceleration to zero without leaving |v| <= lim.v (and, for a
// path speed, without reversing). Trapezoidal profiles may jump in
// acceleration, so there a0 is not matched at all.

/// The acceleration an axis starting at (v0, a0) actually starts with: a0
/// clipped to [-lim.a, lim.a] and to the range from which a jerk ramp to zero
/// acceleration keeps |v| <= max(lim.v, |v0|) (and v >= 0 when `nonnegative`).
/// 0 for trapezoidal limits (lim.j == 0).
double consistent_acceleration(double v0, double a0, const AxisLimits& lim, bool nonnegative);

/// Time-optimal motion from (0, v0, a0) to rest at delta (either sign; a0 as
/// returned by consistent_acceleration). Speeds above lim.v are first braked
/// to lim.v at the limits. The motion may overshoot and come back (a target
/// behind the current direction of motion): the velocity passes through zero
/// in one ramp. Time-optimal for trapezoidal limits; with jerk the
/// acceleration is first brought to zero (not optimal when a0 != 0).
MotionProfile to_rest(double delta, double v0, double a0, const AxisLimits& lim);

/// Fastest stop from (0, v0, a0): decelerate at the limits to velocity zero
/// (and acceleration zero with jerk), wherever that ends. A jerk-limited state
/// decelerating too hard to stop before its velocity crosses zero reverses a
/// little first.
MotionProfile brake(double v0, double a0, const AxisLimits& lim);

/// The phases of brake(v0, a0, lim) for v0 >= 0 in closed form, without
/// building the profile (candidate searches evaluate many): a ramp of
/// duration t1 from a0 to -A (jerk -j), a plateau of tp at -A, a ramp of t3
/// back to zero acceleration; trapezoidal: t1 = t3 = 0, tp = v0 / a. s1, s2:
/// distance where the plateau starts and ends, v1 the speed there at its
/// start; stop: the whole braking distance. `reverses`: the state
/// decelerates too hard to stop without reversing (then only duration and
/// stop are set).
struct BrakeTiming {
  double t1 = 0.0, tp = 0.0, t3 = 0.0, A = 0.0;
  double s1 = 0.0, v1 = 0.0, s2 = 0.0, stop = 0.0, duration = 0.0;
  bool reverses = false;
};
BrakeTiming brake_timing(double v0, double a0, const AxisLimits& lim);

}  // namespace mecanum
