#pragma once
// Clearance of a planned path and what it means for driving it: the exact
// clearance of every segment, the narrow stretches, the refusal of paths that
// leave less than the tracking-error allowance, and speed caps that slow the
// vehicle down where the clearance is below the margin (docs/planning.md).
//
// Clearance is ConfigurationSpace::vehicle_clearance: the distance from the
// vehicle's outline to the nearest obstacle, or from its centre to the
// workspace border. It does not depend on the safety margin.

#include <vector>

#include "core/vec2.hpp"
#include "planning/cspace.hpp"
#include "planning/planner.hpp"

namespace mecanum {

/// mm/s: the lowest speed cap. Tracking error shrinks with speed (measured max
/// 13.0 mm at 200 mm/s, 5.7 at 100, 3.65 at 50); at this speed it stays below
/// kTrackingAllowance.
inline constexpr double kSpeedCapFloor = 50.0;

/// Exact clearance of each segment path[i] -> path[i + 1].
std::vector<double> path_segment_clearance(const ConfigurationSpace& space,
                                           const std::vector<Vec2>& path);

/// Fills r's clearance fields from r.path (margin from the space unless set,
/// min_clearance, segment_clearance, narrow, warnings) and turns an ok result
/// into kTooNarrow when min_clearance < allowance. Does nothing without a path.
void annotate_clearance(const ConfigurationSpace& space, double allowance, PlanResult& r);

/// Speed cap per segment of r.path, mm/s: cruise_speed where the segment's
/// clearance c >= full_speed_clearance, else max(floor, cruise * c /
/// full_speed_clearance) (never above cruise). Tracking error grows about
/// linearly with speed, so the ratio of error to clearance stays that of
/// cruising with the full margin. Empty when cruise_speed, full_speed_clearance
/// or floor_speed is not finite and > 0, or r has no segment clearances.
std::vector<double> segment_speed_caps(const PlanResult& r, double cruise_speed,
                                       double full_speed_clearance = kDefaultSafetyMargin,
                                       double floor_speed = kSpeedCapFloor);

/// The blend tolerance (mm) that keeps every corner blend at least `allowance`
/// from contact: a blend stays within the tolerance of its corner and the
/// clearance is 1-Lipschitz, so corner k may cut min(segment k-1, segment k)
/// - allowance. `requested` <= 0 means "no limit" (as in TrajectoryRequest).
/// Never 0 when the path has corners (0 would mean "no limit" to the
/// trajectory module): at least 0.5 mm. `requested` when there is no corner.
double safe_blend_tolerance(const PlanResult& r, double requested,
                            double allowance = kTrackingAllowance);

}  // namespace mecanum
