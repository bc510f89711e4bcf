// Where a scene's dynamic obstacles are at a time, and how far a point is from them.
#include <cmath>
#include <limits>

#include "planning/geometry.hpp"
#include "planning/scene.hpp"

namespace mecanum {
namespace {

/// Position along a timed path at t (non-decreasing times; clamped at both ends).
Vec2 along(const std::vector<std::array<double, 3>>& path, double t) {
  if (t <= path.front()[2]) return {path.front()[0], path.front()[1]};
  if (t >= path.back()[2]) return {path.back()[0], path.back()[1]};
  // First point with a time > t (binary search: paths may hold thousands of points).
  std::size_t lo = 0, hi = path.size() - 1;  // path[lo].t <= t < path[hi].t
  while (hi - lo > 1) {
    const std::size_t mid = lo + (hi - lo) / 2;
    (path[mid][2] <= t ? lo : hi) = mid;
  }
  const auto &a = path[lo], &b = path[hi];
  const double s = (t - a[2]) / (b[2] - a[2]);  // b.t > t >= a.t, so no division by 0
  return {a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])};
}

}  // namespace

std::optional<Obstacle> DynamicObstacle::at(double t) const {
  if (!(t >= appear && t < vanish)) return std::nullopt;
  const auto* c = std::get_if<CircleObstacle>(&shape);
  if (!c || path.empty()) return shape;
  double when = t;
  const double t0 = path.front()[2], period = path.back()[2] - t0;
  if (loop && period > 0 && t > t0) when = t0 + std::fmod(t - t0, period);
  return CircleObstacle{along(path, when), c->r};
}

double obstacle_distance(const Obstacle& o, Vec2 p) {
  if (const auto* c = std::get_if<CircleObstacle>(&o))
    return std::max(0.0, (p - c->centre).norm() - c->r);
  return geom::polygon_distance(p, std::get<PolygonObstacle>(o).points);
}

BoundingCircle bounding_circle(const Obstacle& o) {
  if (const auto* c = std::get_if<CircleObstacle>(&o)) return {c->centre, c->r};
  // Centre of the bounding box: not the smallest circle, but within sqrt(2) of it.
  const auto& p = std::get<PolygonObstacle>(o).points;
  Vec2 lo = p.front(), hi = p.front();
  for (const Vec2& q : p) {
    lo = {std::min(lo.x, q.x), std::min(lo.y, q.y)};
    hi = {std::max(hi.x, q.x), std::max(hi.y, q.y)};
  }
  const Vec2 mid = (lo + hi) * 0.5;
  double r = 0;
  for (const Vec2& q : p) r = std::max(r, (q - mid).norm());
  return {mid, r};
}

double dynamic_obstacle_distance(const std::vector<DynamicObstacle>& obstacles, Vec2 p, double t) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& d : obstacles)
    if (const auto o = d.at(t)) best = std::min(best, obstacle_distance(*o, p));
  return best;
}

}  // namespace mecanum
