#pragma once
// The obstacle layer's points as temporary obstacles for the planner: points
// clustered on a grid into circles that cover them plus point_radius (the
// sonar's noise and the arc's spacing), at most max_obstacles (the nearest
// to the vehicle first), so the planner's cost stays bounded. The planner
// inflates them like the scene's own obstacles (vehicle radius + margin).

#include <cstddef>
#include <vector>

#include "planning/scene.hpp"
#include "safety/obstacle_layer.hpp"

namespace mecanum::safety {

struct DetectedObstacleConfig {
  double cell = 200.0;  ///< mm: points closer than a cell share a circle
  /// mm around each point: the sonar's noise (1 % + 5 mm, 35 mm at 3 m) plus
  /// the fields' lateral margin (60 mm), so a path the planner finds passes
  /// the obstacle outside the protective field's width; and 100 mm more for a
  /// person who stopped on the way and walks on while the vehicle passes: the
  /// echoes do not tell them from a box, and they step into the vehicle's side
  /// from a blind sector (docs/safety.md "A person who stops on the way";
  /// lockstep, 29 scenes x 32 seeds: 52 runs in contact with 100, 7 with 200).
  double point_radius = 200.0;
  /// mm instead while a sensor has failed: the heading turns so that another one
  /// looks ahead, and the arcs of the turned cones already reach 300-550 mm beyond
  /// a box's faces; the wider pass cost those detours 2-4 s each (dynamic/sonar-dies
  /// within the time bound 9 -> 0 of 16).
  double degraded_point_radius = 100.0;
  std::size_t max_obstacles = 32;
};

/// Circles covering `points`; none of them, inflated by `inflation`, covers
/// `vehicle` (shrunk, or left out when it would vanish): the vehicle must be
/// able to plan out of where it stands.
std::vector<Obstacle> detected_obstacles(const std::vector<ObstaclePoint>& points, Vec2 vehicle,
                                         double inflation, const DetectedObstacleConfig& cfg = {});

}  // namespace mecanum::safety
