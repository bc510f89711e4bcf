#pragma once
// The path-speed profile: arc length over time along a Path, under the path
// speed limit, the per-element speed caps and the total acceleration limit
// (tangential and centripetal), starting at any arc length with any speed the
// path allows there, ending at rest at the path's end.

#include "core/result.hpp"
#include "trajectory/limits.hpp"
#include "trajectory/motion_profile.hpp"
#include "trajectory/path.hpp"

namespace mecanum {

/// Time-optimal speed profile along path from arc length s_start (speed
/// v_start, acceleration 0) to rest at path.length(): time-optimal 1-D
/// profiles on the lines; with lim.j == 0 constant tangential acceleration on
/// each slice of a curve (friction circle); with lim.j > 0 constant speed through
/// curved elements (clothoids, arcs) at the speed their acceleration and jerk
/// allow. The profile's position is the absolute arc length. Fails when
/// v_start cannot be kept within the limits (e.g. too fast for a curve just
/// ahead).
Result<MotionProfile> profile_along(const Path& path, const AxisLimits& lim, double s_start = 0.0,
                                    double v_start = 0.0);

/// The highest constant speed at which a curved element can be run under lim
/// (its speed cap included); lim.v for lines.
double element_speed_cap(const PathElement& e, const AxisLimits& lim);

}  // namespace mecanum
