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

/// Time and distance of the fastest velocity change v0 -> v1 under lim.
double ramp_time(double v0, double v1, const AxisLimits& lim);
double ramp_distance(double v0, double v1, const AxisLimits& lim);

/// Highest speed reachable from v0 within `distance` (capped at lim.v).
double reachable_speed(double v0, double distance, const AxisLimits& lim);

}  // namespace mecanum
