#pragma once
// Configuration space of a disc-shaped vehicle: its centre must stay in the
// workspace box and farther than `inflation` (vehicle radius + safety margin)
// from every obstacle. Tests are exact: a circle obstacle of radius r blocks
// the disc of radius r + inflation, a polygon blocks its Minkowski sum with a
// disc of radius `inflation` (distance to the polygon <= inflation). Touching
// counts as collision, so every accepted configuration has clearance > 0.

#include <cstdint>
#include <string>
#include <vector>

#include "core/vec2.hpp"
#include "planning/scene.hpp"

namespace mecanum {

class ConfigurationSpace {
 public:
  struct Circle {
    Vec2 centre;
    double radius;  ///< inflated radius
  };
  struct Polygon {
    std::vector<Vec2> points;
    Vec2 lo, hi;  ///< bounding box of the inflated polygon
  };

  /// Inflation = scene.vehicle_radius + scene.safety_margin + extra.
  explicit ConfigurationSpace(const Scene& scene, double extra_inflation = 0.0);
  /// Obstacles inflated by the vehicle radius alone: what physically collides
  /// (the safety margin is the planner's cushion, not physics).
  static ConfigurationSpace vehicle_outline(const Scene& scene) {
    return ConfigurationSpace(scene, -scene.safety_margin);
  }

  [[nodiscard]] const Workspace& workspace() const { return ws_; }
  [[nodiscard]] double inflation() const { return inflation_; }
  [[nodiscard]] const std::vector<Circle>& circles() const { return circles_; }
  [[nodiscard]] const std::vector<Polygon>& polygons() const { return polygons_; }

  [[nodiscard]] bool in_workspace(Vec2 p) const {
    return p.x >= ws_.xmin && p.x <= ws_.xmax && p.y >= ws_.ymin && p.y <= ws_.ymax;
  }
  /// Inside the workspace and clear of every inflated obstacle.
  [[nodiscard]] bool point_free(Vec2 p) const;
  /// The whole straight segment ab is free (the workspace is convex, so its
  /// end points decide that part).
  [[nodiscard]] bool segment_free(Vec2 a, Vec2 b) const;
  /// Distance from p to the nearest (physical) obstacle minus the inflation:
  /// > 0 free, <= 0 in collision. Ignores the workspace border.
  [[nodiscard]] double clearance(Vec2 p) const;
  /// Smallest clearance along segment ab (exact for circles and polygons).
  [[nodiscard]] double segment_clearance(Vec2 a, Vec2 b) const;
  /// Why p is not free ("inside obstacle 2 (circle) by 35.0 mm", "outside the
  /// workspace by 12.0 mm in x"); empty when it is free.
  [[nodiscard]] std::string explain(Vec2 p) const;

 private:
  /// Broad phase for circles: a uniform grid; each cell lists the circles
  /// whose inflated disc overlaps it. Short segments (the planners' steps)
  /// test only the circles of the few cells they touch.
  struct Grid {
    double cell = 0;
    int nx = 0, ny = 0;
    std::vector<std::vector<std::uint32_t>> cells;
  };
  [[nodiscard]] bool circles_clear(Vec2 a, Vec2 b) const;

  Grid grid_;
  Workspace ws_;
  double inflation_;
  std::vector<Circle> circles_;
  std::vector<Polygon> polygons_;
  std::vector<std::size_t> circle_index_, polygon_index_;  ///< scene obstacle numbers
};

}  // namespace mecanum
