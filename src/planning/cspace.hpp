#pragma once
// Configuration space of a disc-shaped vehicle: its centre must stay in the
// workspace box shrunk by the safety margin and farther than `inflation`
// (vehicle radius + safety margin) from every obstacle. Tests are exact: a circle obstacle of
// radius r blocks the disc of radius r + inflation, a polygon blocks its Minkowski sum with a disc
// of radius `inflation` (distance to the polygon <= inflation). Touching counts as collision, so
// every accepted configuration has clearance > 0.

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

  /// Inflation = scene.vehicle_radius + scene.safety_margin + extra; the
  /// margin (safety_margin + extra) also keeps the centre off the workspace
  /// border, because leaving the workspace is as bad as touching an obstacle.
  explicit ConfigurationSpace(const Scene& scene, double extra_inflation = 0.0);
  /// Obstacles inflated by the vehicle radius alone: what physically collides
  /// (the safety margin is the planner's cushion, not physics).
  static ConfigurationSpace vehicle_outline(const Scene& scene) {
    return ConfigurationSpace(scene, -scene.safety_margin);
  }

  [[nodiscard]] const Workspace& workspace() const { return ws_; }
  [[nodiscard]] double inflation() const { return inflation_; }
  [[nodiscard]] double vehicle_radius() const { return inflation_ - margin_; }
  /// Clearance this space keeps beyond the vehicle's outline (may be < 0 when
  /// built with a negative extra inflation; the border then keeps none).
  [[nodiscard]] double margin() const { return margin_; }
  /// The same obstacles and vehicle with another safety margin (>= 0).
  [[nodiscard]] ConfigurationSpace with_margin(double margin) const;
  /// mm: the extension range planners use when asked for none (computed
  /// once here, docs/planning.md "Default step").
  [[nodiscard]] double default_step() const { return default_step_; }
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
  /// Exact clearance of the vehicle at p, independent of the margin: the
  /// distance from its outline (disc of the vehicle radius) to the nearest
  /// obstacle, or from its centre to the workspace border, whichever is less.
  /// <= 0 in contact or outside the workspace.
  [[nodiscard]] double vehicle_clearance(Vec2 p) const;
  /// Smallest vehicle_clearance along segment ab (exact: obstacles by exact
  /// segment distances; the border's minimum lies at an end point because the
  /// distance to a convex box's boundary is concave inside it).
  [[nodiscard]] double vehicle_clearance(Vec2 a, Vec2 b) const;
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
  [[nodiscard]] bool in_box(Vec2 p) const {
    return p.x >= box_.xmin && p.x <= box_.xmax && p.y >= box_.ymin && p.y <= box_.ymax;
  }
  [[nodiscard]] double border_distance(Vec2 p) const;

  Grid grid_;
  Workspace ws_;
  Workspace box_;  ///< ws_ shrunk by the margin: where the centre may go
  double inflation_;
  double margin_;
  double default_step_ = 0.0;
  Scene scene_;  ///< the physical obstacles, for with_margin
  std::vector<Circle> circles_;
  std::vector<Polygon> polygons_;
  std::vector<std::size_t> circle_index_, polygon_index_;  ///< scene obstacle numbers
};

}  // namespace mecanum
