#include "trajectory/path.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/units.hpp"

namespace mecanum {

Vec2 PathElement::point_at(double ds) const {
  if (kind == Kind::kLine) return start + dir * ds;
  // Rotate the start radius vector about the centre by the travelled angle.
  return centre + rotate(start - centre, turn * ds / radius);
}

Vec2 PathElement::tangent_at(double ds) const {
  if (kind == Kind::kLine) return dir;
  return rotate(dir, turn * ds / radius);
}

Result<Path> Path::through(std::span<const Vec2> points, double blend_radius) {
  using R = Result<Path>;
  if (points.empty()) return R::fail("a path needs at least one point");
  if (!(blend_radius >= 0.0) || !std::isfinite(blend_radius))
    return R::fail(fmt::format("blend radius must be >= 0 mm (got {})", blend_radius));
  std::vector<Vec2> pts;
  for (const Vec2& p : points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return R::fail("path point is not finite");
    if (pts.empty() || (p - pts.back()).norm() > 1e-9) pts.push_back(p);
  }
  Path path;
  path.start_ = pts.front();
  path.end_ = pts.back();
  const std::size_t n = pts.size();
  if (n == 1) return R::ok(std::move(path));

  // Per interior corner k (1..n-2): tangent length and arc radius (0 = sharp).
  std::vector<double> seg_len(n - 1);
  std::vector<Vec2> seg_dir(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    seg_len[i] = (pts[i + 1] - pts[i]).norm();
    seg_dir[i] = (pts[i + 1] - pts[i]) / seg_len[i];
  }
  std::vector<double> tangent(n, 0.0), radius(n, 0.0), turn_angle(n, 0.0);
  std::vector<bool> sharp(n, false);
  constexpr double kMaxTurn = kPi * (179.0 / 180.0);
  for (std::size_t k = 1; k + 1 < n; ++k) {
    const Vec2 u1 = seg_dir[k - 1], u2 = seg_dir[k];
    const double delta = std::atan2(u1.cross(u2), u1.dot(u2));
    turn_angle[k] = delta;
    if (std::abs(delta) < 1e-9) continue;  // collinear: nothing to blend
    if (std::abs(delta) > kMaxTurn || blend_radius == 0.0) {
      sharp[k] = true;
      continue;
    }
    const double t_half = std::tan(std::abs(delta) / 2);
    const double t_max = 0.5 * std::min(seg_len[k - 1], seg_len[k]);
    radius[k] = std::min(blend_radius, t_max / t_half);
    tangent[k] = radius[k] * t_half;
  }

  double s = 0.0;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    // Line from the end of corner i's arc to the start of corner i+1's arc.
    const double len = seg_len[i] - tangent[i] - tangent[i + 1];
    PathElement line;
    line.kind = PathElement::Kind::kLine;
    line.s0 = s;
    line.length = std::max(0.0, len);
    line.start = pts[i] + seg_dir[i] * tangent[i];
    line.dir = seg_dir[i];
    path.stop_before_.push_back(i > 0 && sharp[i]);
    path.elements_.push_back(line);
    s += line.length;
    const std::size_t k = i + 1;
    if (k + 1 < n && radius[k] > 0.0) {
      PathElement arc;
      arc.kind = PathElement::Kind::kArc;
      arc.s0 = s;
      arc.radius = radius[k];
      arc.turn = turn_angle[k] > 0 ? 1.0 : -1.0;
      arc.length = radius[k] * std::abs(turn_angle[k]);
      arc.start = pts[k] - seg_dir[i] * tangent[k];
      arc.dir = seg_dir[i];
      arc.centre = arc.start + Vec2{-arc.dir.y, arc.dir.x} * (arc.turn * arc.radius);
      path.stop_before_.push_back(false);
      path.elements_.push_back(arc);
      s += arc.length;
    }
  }
  path.length_ = s;
  return R::ok(std::move(path));
}

std::size_t Path::element_at(double s) const {
  if (elements_.empty()) return 0;
  auto it = std::upper_bound(elements_.begin(), elements_.end(), s,
                             [](double x, const PathElement& e) { return x < e.s0; });
  return it == elements_.begin() ? 0 : static_cast<std::size_t>(it - elements_.begin() - 1);
}

Vec2 Path::point_at(double s) const {
  if (elements_.empty() || s <= 0.0) return start_;
  if (s >= length_) return end_;
  const PathElement& e = elements_[element_at(s)];
  return e.point_at(s - e.s0);
}

}  // namespace mecanum
