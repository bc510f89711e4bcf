#pragma once
// Exact planar distance primitives used by the configuration space.

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>

#include "core/vec2.hpp"

namespace mecanum::geom {

/// Squared distance from p to segment ab (Bourke's point-to-line, clamped).
inline double point_segment_dist_sq(Vec2 p, Vec2 a, Vec2 b) {
  const Vec2 ab = b - a;
  const double len2 = ab.norm_sq();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + ab * t - p).norm_sq();
}

/// True if segments ab and cd share a point (touching counts).
inline bool segments_intersect(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  auto orient = [](Vec2 p, Vec2 q, Vec2 r) {
    const double v = (q - p).cross(r - p);
    return (v > 0) - (v < 0);
  };
  auto on_segment = [](Vec2 p, Vec2 q, Vec2 r) {  // r collinear with pq: within its box?
    return std::min(p.x, q.x) <= r.x && r.x <= std::max(p.x, q.x) && std::min(p.y, q.y) <= r.y &&
           r.y <= std::max(p.y, q.y);
  };
  const int o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a), o4 = orient(c, d, b);
  if (o1 != o2 && o3 != o4) return true;
  return (o1 == 0 && on_segment(a, b, c)) || (o2 == 0 && on_segment(a, b, d)) ||
         (o3 == 0 && on_segment(c, d, a)) || (o4 == 0 && on_segment(c, d, b));
}

/// Squared distance between segments ab and cd (0 when they intersect).
inline double segment_segment_dist_sq(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  if (segments_intersect(a, b, c, d)) return 0.0;
  return std::min(std::min(point_segment_dist_sq(a, c, d), point_segment_dist_sq(b, c, d)),
                  std::min(point_segment_dist_sq(c, a, b), point_segment_dist_sq(d, a, b)));
}

/// Point in polygon (even-odd rule; boundary points may go either way, which
/// is harmless here because the boundary is at distance 0 <= inflation).
inline bool point_in_polygon(Vec2 p, std::span<const Vec2> poly) {
  bool inside = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Vec2 a = poly[i], b = poly[j];
    if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x)
      inside = !inside;
  }
  return inside;
}

/// Distance from p to a polygon's region (0 inside).
inline double polygon_distance(Vec2 p, std::span<const Vec2> poly) {
  if (point_in_polygon(p, poly)) return 0.0;
  double d2 = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++)
    d2 = std::min(d2, point_segment_dist_sq(p, poly[j], poly[i]));
  return std::sqrt(d2);
}

}  // namespace mecanum::geom
