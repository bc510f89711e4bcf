#pragma once
// Turn geometry for trajectories that start while moving: a curve that leaves
// a point along the current direction of travel and joins the straight line
// to a target, sized so that it can be run at a given constant speed.
//
//  - Trapezoidal limits: a circular arc of radius R = w^2 / a (the centripetal
//    acceleration at speed w is exactly a), then the tangent from the target.
//  - Jerk limits: clothoid - arc - clothoid (curvature ramps at the sharpness
//    the jerk allows at speed w, so acceleration and jerk stay bounded), or a
//    symmetric clothoid pair when the turn is too small for the arc.
//
// Closed form for the arc cases: a clothoid - arc - clothoid turn is tangent
// to its entry and exit lines exactly like an arc of radius rho around the
// same centre (rho = the centre's distance from the entry line), entered x_c
// before that arc's tangent point; the exit line is the tangent from the
// target to the rho-circle.

#include <array>
#include <optional>
#include <utility>

#include "core/vec2.hpp"
#include "trajectory/limits.hpp"
#include "trajectory/path.hpp"

namespace mecanum {

struct Turn {
  std::array<PathElement, 4> elements;  ///< [0, count): s0 relative to the turn's start
  int count = 0;
  Vec2 join;                 ///< where the turn meets the straight line to the target
  Vec2 exit_dir;             ///< unit direction of that line
  double length = 0.0;       ///< arc length of the turn
  double exit_length = 0.0;  ///< join -> target
};

/// The turn from `start` (unit direction of travel `dir`) toward `target`,
/// runnable at constant speed `speed` > 0 under lim; nullopt when the target
/// lies too close for that speed (inside the turning circle).
std::optional<Turn> turn_toward(Vec2 start, Vec2 dir, Vec2 target, double speed, const Limits& lim);

/// The same turn's (length, exit_length) only, without building its elements
/// (for evaluating many candidates quickly).
std::optional<std::pair<double, double>> turn_lengths(Vec2 start, Vec2 dir, Vec2 target,
                                                      double speed, const Limits& lim);

}  // namespace mecanum
