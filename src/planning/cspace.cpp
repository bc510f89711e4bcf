#include "planning/cspace.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "planning/geometry.hpp"

namespace mecanum {
namespace {

using geom::polygon_distance;

double segment_polygon_distance(Vec2 a, Vec2 b, const std::vector<Vec2>& poly) {
  if (geom::point_in_polygon(a, poly) || geom::point_in_polygon(b, poly)) return 0.0;
  double d2 = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++)
    d2 = std::min(d2, geom::segment_segment_dist_sq(a, b, poly[j], poly[i]));
  return std::sqrt(d2);
}

/// The default extension range (docs/planning.md, "Default step"): the mean
/// spacing of the obstacles, sqrt(area / (obstacles + 1)), at most 0.4 x the
/// workspace's diagonal. A step is all or nothing (a blocked extension adds no
/// node), so steps much longer than the spacing are mostly trapped in clutter,
/// while in open halls long steps cross the space in a few extensions.
double step_from_scene(const Workspace& ws, std::size_t obstacles) {
  const double w = ws.xmax - ws.xmin, h = ws.ymax - ws.ymin;
  const double spacing = std::sqrt(w * h / static_cast<double>(obstacles + 1));
  return std::min(spacing, 0.4 * std::hypot(w, h));
}

bool boxes_overlap(Vec2 a, Vec2 b, Vec2 lo, Vec2 hi) {
  return std::max(a.x, b.x) >= lo.x && std::min(a.x, b.x) <= hi.x && std::max(a.y, b.y) >= lo.y &&
         std::min(a.y, b.y) <= hi.y;
}

}  // namespace

ConfigurationSpace::ConfigurationSpace(const Scene& scene, double extra)
    : ws_(scene.workspace),
      box_(scene.workspace),
      inflation_(scene.vehicle_radius + scene.safety_margin + extra),
      margin_(scene.safety_margin + extra),
      scene_(scene) {
  scene_.safety_margin = margin_;
  const double shrink = std::max(0.0, margin_);
  box_ = {ws_.xmin + shrink, ws_.xmax - shrink, ws_.ymin + shrink, ws_.ymax - shrink};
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
  default_step_ = step_from_scene(ws_, circles_.size() + polygons_.size());

  // Grid only where it pays: enough circles to make brute force the cost.
  if (circles_.size() >= 8) {
    grid_.cell = 250.0;
    grid_.nx = std::max(1, static_cast<int>(std::ceil((ws_.xmax - ws_.xmin) / grid_.cell)));
    grid_.ny = std::max(1, static_cast<int>(std::ceil((ws_.ymax - ws_.ymin) / grid_.cell)));
    if (static_cast<long>(grid_.nx) * grid_.ny > 1'000'000) {  // huge halls: coarser cells
      grid_.cell *= std::sqrt(static_cast<double>(grid_.nx) * grid_.ny / 1e6);
      grid_.nx = static_cast<int>(std::ceil((ws_.xmax - ws_.xmin) / grid_.cell));
      grid_.ny = static_cast<int>(std::ceil((ws_.ymax - ws_.ymin) / grid_.cell));
    }
    grid_.cells.resize(static_cast<std::size_t>(grid_.nx) * static_cast<std::size_t>(grid_.ny));
    auto cell_of = [&](double v, double lo, int n) {
      return std::clamp(static_cast<int>(std::floor((v - lo) / grid_.cell)), 0, n - 1);
    };
    for (std::uint32_t i = 0; i < circles_.size(); ++i) {
      const Circle& c = circles_[i];
      // Cells are clamped at the border, so a disc reaching outside the
      // workspace is listed in the border cells (queries clamp the same way).
      for (int y = cell_of(c.centre.y - c.radius, ws_.ymin, grid_.ny);
           y <= cell_of(c.centre.y + c.radius, ws_.ymin, grid_.ny); ++y)
        for (int x = cell_of(c.centre.x - c.radius, ws_.xmin, grid_.nx);
             x <= cell_of(c.centre.x + c.radius, ws_.xmin, grid_.nx); ++x)
          grid_.cells[static_cast<std::size_t>(y * grid_.nx + x)].push_back(i);
    }
  }
}

bool ConfigurationSpace::circles_clear(Vec2 a, Vec2 b) const {
  auto test = [&](const Circle& c) {
    return geom::point_segment_dist_sq(c.centre, a, b) > c.radius * c.radius;
  };
  if (grid_.nx > 0) {
    const int x0 =
        std::clamp(static_cast<int>((std::min(a.x, b.x) - ws_.xmin) / grid_.cell), 0, grid_.nx - 1);
    const int x1 =
        std::clamp(static_cast<int>((std::max(a.x, b.x) - ws_.xmin) / grid_.cell), 0, grid_.nx - 1);
    const int y0 =
        std::clamp(static_cast<int>((std::min(a.y, b.y) - ws_.ymin) / grid_.cell), 0, grid_.ny - 1);
    const int y1 =
        std::clamp(static_cast<int>((std::max(a.y, b.y) - ws_.ymin) / grid_.cell), 0, grid_.ny - 1);
    if ((x1 - x0 + 1) * (y1 - y0 + 1) <= 9) {  // a short segment: the cells it may touch
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x)
          for (std::uint32_t i : grid_.cells[static_cast<std::size_t>(y * grid_.nx + x)])
            if (!test(circles_[i])) return false;
      return true;
    }
  }
  for (const auto& c : circles_)
    if (!test(c)) return false;
  return true;
}

ConfigurationSpace ConfigurationSpace::with_margin(double margin) const {
  Scene s = scene_;
  s.safety_margin = margin;
  return ConfigurationSpace(s);
}

double ConfigurationSpace::border_distance(Vec2 p) const {
  return std::min(std::min(p.x - ws_.xmin, ws_.xmax - p.x),
                  std::min(p.y - ws_.ymin, ws_.ymax - p.y));
}

double ConfigurationSpace::vehicle_clearance(Vec2 p) const {
  // clearance() subtracts radius + margin; adding the margin back leaves the radius.
  return std::min(border_distance(p), clearance(p) + margin_);
}

double ConfigurationSpace::vehicle_clearance(Vec2 a, Vec2 b) const {
  return std::min(std::min(border_distance(a), border_distance(b)),
                  segment_clearance(a, b) + margin_);
}

bool ConfigurationSpace::point_free(Vec2 p) const {
  if (!in_box(p)) return false;
  if (!circles_clear(p, p)) return false;
  for (const auto& poly : polygons_) {
    if (!boxes_overlap(p, p, poly.lo, poly.hi)) continue;
    if (polygon_distance(p, poly.points) <= inflation_) return false;
  }
  return true;
}

bool ConfigurationSpace::segment_free(Vec2 a, Vec2 b) const {
  if (!in_box(a) || !in_box(b)) return false;
  if (!circles_clear(a, b)) return false;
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
  if (!in_box(p))
    return fmt::format(
        "is {:.1f} mm from the workspace border, closer than the safety margin of {:.1f} mm",
        border_distance(p), margin_);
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
