#include "planning/cspace.hpp"

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "planning/geometry.hpp"

namespace mecanum {
namespace {

/// Distance from p to a polygon (0 inside).
double polygon_distance(Vec2 p, const std::vector<Vec2>& poly) {
  if (geom::point_in_polygon(p, poly)) return 0.0;
  double d2 = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++)
    d2 = std::min(d2, geom::point_segment_dist_sq(p, poly[j], poly[i]));
  return std::sqrt(d2);
}

double segment_polygon_distance(Vec2 a, Vec2 b, const std::vector<Vec2>& poly) {
  if (geom::point_in_polygon(a, poly) || geom::point_in_polygon(b, poly)) return 0.0;
  double d2 = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++)
    d2 = std::min(d2, geom::segment_segment_dist_sq(a, b, poly[j], poly[i]));
  return std::sqrt(d2);
}

bool boxes_overlap(Vec2 a, Vec2 b, Vec2 lo, Vec2 hi) {
  return std::max(a.x, b.x) >= lo.x && std::min(a.x, b.x) <= hi.x && std::max(a.y, b.y) >= lo.y &&
         std::min(a.y, b.y) <= hi.y;
}

}  // namespace

ConfigurationSpace::ConfigurationSpace(const Scene& scene, double extra)
    : ws_(scene.workspace), inflation_(scene.vehicle_radius + scene.safety_margin + extra) {
  for (std::size_t i = 0; i < scene.obstacles.size(); ++i) {
    if (const auto* c = std::get_if<CircleObstacle>(&scene.obstacles[i])) {
      circles_.push_back({c->centre, c->r + inflation_});
      circle_index_.push_back(i);
    } else {
      const auto& p = std::get<PolygonObstacle>(scene.obstacles[i]);
      Polygon poly{p.points, p.points[0], p.points[0]};
      for (const Vec2& q : p.points) {
        poly.lo = {std::min(poly.lo.x, q.x), std::min(poly.lo.y, q.y)};
        poly.hi = {std::max(poly.hi.x, q.x), std::max(poly.hi.y, q.y)};
      }
      poly.lo -= Vec2{inflation_, inflation_};
      poly.hi += Vec2{inflation_, inflation_};
      polygons_.push_back(std::move(poly));
      polygon_index_.push_back(i);
    }
  }
}

bool ConfigurationSpace::point_free(Vec2 p) const {
  if (!in_workspace(p)) return false;
  for (const auto& c : circles_)
    if ((p - c.centre).norm_sq() <= c.radius * c.radius) return false;
  for (const auto& poly : polygons_) {
    if (!boxes_overlap(p, p, poly.lo, poly.hi)) continue;
    if (polygon_distance(p, poly.points) <= inflation_) return false;
  }
  return true;
}

bool ConfigurationSpace::segment_free(Vec2 a, Vec2 b) const {
  if (!in_workspace(a) || !in_workspace(b)) return false;
  for (const auto& c : circles_)
    if (geom::point_segment_dist_sq(c.centre, a, b) <= c.radius * c.radius) return false;
  for (const auto& poly : polygons_) {
    if (!boxes_overlap(a, b, poly.lo, poly.hi)) continue;
    if (segment_polygon_distance(a, b, poly.points) <= inflation_) return false;
  }
  return true;
}

double ConfigurationSpace::clearance(Vec2 p) const {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& c : circles_) best = std::min(best, (p - c.centre).norm() - c.radius);
  for (const auto& poly : polygons_)
    best = std::min(best, polygon_distance(p, poly.points) - inflation_);
  return best;
}

double ConfigurationSpace::segment_clearance(Vec2 a, Vec2 b) const {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& c : circles_)
    best = std::min(best, std::sqrt(geom::point_segment_dist_sq(c.centre, a, b)) - c.radius);
  for (const auto& poly : polygons_)
    best = std::min(best, segment_polygon_distance(a, b, poly.points) - inflation_);
  return best;
}

std::string ConfigurationSpace::explain(Vec2 p) const {
  if (!std::isfinite(p.x) || !std::isfinite(p.y)) return "is not a finite position";
  if (p.x < ws_.xmin)
    return fmt::format("is outside the workspace by {:.1f} mm (x < xmin)", ws_.xmin - p.x);
  if (p.x > ws_.xmax)
    return fmt::format("is outside the workspace by {:.1f} mm (x > xmax)", p.x - ws_.xmax);
  if (p.y < ws_.ymin)
    return fmt::format("is outside the workspace by {:.1f} mm (y < ymin)", ws_.ymin - p.y);
  if (p.y > ws_.ymax)
    return fmt::format("is outside the workspace by {:.1f} mm (y > ymax)", p.y - ws_.ymax);
  for (std::size_t i = 0; i < circles_.size(); ++i) {
    const double d = (p - circles_[i].centre).norm();
    if (d <= circles_[i].radius)
      return fmt::format("is inside obstacle {} (circle, inflated) by {:.1f} mm", circle_index_[i],
                         circles_[i].radius - d);
  }
  for (std::size_t i = 0; i < polygons_.size(); ++i) {
    const double d = polygon_distance(p, polygons_[i].points);
    if (d <= inflation_)
      return fmt::format("is inside obstacle {} (polygon, inflated) by {:.1f} mm",
                         polygon_index_[i], inflation_ - d);
  }
  return {};
}

}  // namespace mecanum
