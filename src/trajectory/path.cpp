#include "trajectory/path.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/units.hpp"

namespace mecanum {
namespace {

Vec2 left_of(Vec2 u) {
  return {-u.y, u.x};
}

}  // namespace

Vec2 clothoid_point(double kappa_rate, double tau) {
  // x = tau * sum (-1)^n th^(2n) / ((2n)! (4n+1)),  y = tau * sum (-1)^n th^(2n+1) / ((2n+1)!
  // (4n+3)) with th = kappa_rate * tau^2 / 2, the heading reached at tau.
  const double th = 0.5 * kappa_rate * tau * tau;
  double x = 0.0, y = 0.0, term = 1.0;  // term = th^k / k!
  for (int k = 0; k < 30; ++k) {
    const double sign = (k / 2) % 2 == 0 ? 1.0 : -1.0;
    if (k % 2 == 0)
      x += sign * term / (2 * k + 1);
    else
      y += sign * term / (2 * k + 1);
    term *= th / (k + 1);
    if (term < 1e-17) break;
  }
  return {tau * x, tau * y};
}

Vec2 PathElement::curved_point_at(double ds) const {
  if (kind == Kind::kArc) return centre + rotate(start - centre, turn * ds / radius);
  const double tau = leaving ? length - ds : ds;
  const Vec2 q = clothoid_point(kappa_rate, tau);
  const double side = leaving ? -turn : turn;  // a leaving clothoid is traced back from its end
  return anchor + anchor_dir * q.x + left_of(anchor_dir) * (side * q.y);
}

Vec2 PathElement::curved_tangent_at(double ds) const {
  if (kind == Kind::kArc) return rotate(dir, turn * ds / radius);
  const double tau = leaving ? length - ds : ds;
  const double th = 0.5 * kappa_rate * tau * tau;
  const double side = leaving ? -turn : turn;
  const Vec2 t = anchor_dir * std::cos(th) + left_of(anchor_dir) * (side * std::sin(th));
  return leaving ? -t : t;
}

Result<Path> Path::through(std::span<const Vec2> points, double blend_radius, BlendShape shape,
                           double tolerance, std::span<const double> segment_caps,
                           std::span<const double> corner_tolerance) {
  using R = Result<Path>;
  if (points.empty()) return R::fail("a path needs at least one point");
  if (!(blend_radius >= 0.0) || !std::isfinite(blend_radius))
    return R::fail(fmt::format("blend radius must be >= 0 mm (got {})", blend_radius));
  if (!(tolerance >= 0.0) || !std::isfinite(tolerance))
    return R::fail(fmt::format("blend tolerance must be >= 0 mm (got {})", tolerance));
  if (!segment_caps.empty() && segment_caps.size() + 1 != points.size())
    return R::fail(fmt::format("{} segment speed caps given for {} segments", segment_caps.size(),
                               points.size() - 1));
  for (double c : segment_caps)
    if (!(c > 0.0)) return R::fail(fmt::format("segment speed cap must be > 0 mm/s (got {})", c));
  if (!corner_tolerance.empty() && corner_tolerance.size() != points.size())
    return R::fail(fmt::format("{} corner tolerances given for {} points", corner_tolerance.size(),
                               points.size()));
  for (double c : corner_tolerance)
    if (!(c >= 0.0) || !std::isfinite(c))
      return R::fail(fmt::format("corner tolerance must be >= 0 mm (got {})", c));
  // Bounds combine as the lower positive one (0: none).
  auto tighter = [](double a, double b) { return a > 0.0 && b > 0.0 ? std::min(a, b) : a + b; };
  // The bound at input point i: its own and the common one.
  auto bound_of = [&](std::size_t i) {
    return tighter(corner_tolerance.empty() ? 0.0 : corner_tolerance[i], tolerance);
  };
  auto cap_of = [&](std::size_t seg) {
    return segment_caps.empty() ? std::numeric_limits<double>::infinity() : segment_caps[seg];
  };
  Path path;
  if (points.size() == 2 && (points[1] - points[0]).norm() > 1e-9 && std::isfinite(points[0].x) &&
      std::isfinite(points[0].y) && std::isfinite(points[1].x) && std::isfinite(points[1].y)) {
    // Point-to-point: one straight line, without the corner machinery.
    PathElement line;
    line.length = (points[1] - points[0]).norm();
    line.start = points[0];
    line.dir = (points[1] - points[0]) / line.length;
    line.speed_cap = cap_of(0);
    path.elements_.push_back(line);
    path.length_ = line.length;
    path.start_ = points[0];
    path.end_ = points[1];
    return R::ok(std::move(path));
  }
  std::vector<Vec2> pts;
  std::vector<double> caps;  // caps[i]: segment pts[i] -> pts[i+1] (the input segment ending there)
  std::vector<double> bounds;  // bounds[i]: pts[i]'s blend bound (a dropped duplicate's counts)
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec2& p = points[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return R::fail("path point is not finite");
    if (pts.empty() || (p - pts.back()).norm() > 1e-9) {
      if (!pts.empty()) caps.push_back(cap_of(i - 1));
      pts.push_back(p);
      bounds.push_back(bound_of(i));
    } else {
      bounds.back() = tighter(bounds.back(), bound_of(i));
    }
  }
  path.start_ = pts.front();
  path.end_ = pts.back();
  const std::size_t n = pts.size();
  if (n == 1) return R::ok(std::move(path));

  std::vector<double> seg_len(n - 1);
  std::vector<Vec2> seg_dir(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    seg_len[i] = (pts[i + 1] - pts[i]).norm();
    seg_dir[i] = (pts[i + 1] - pts[i]) / seg_len[i];
  }
  // Per interior corner k: signed turning angle, footprint (distance from the
  // corner where the blend starts and ends), sharp = stop there.
  std::vector<double> turn_angle(n, 0.0), footprint(n, 0.0);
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
    const double t_max = 0.5 * std::min(seg_len[k - 1], seg_len[k]);
    double radius = blend_radius;
    if (bounds[k] > 0.0)
      radius = std::min(radius, bounds[k] / (1.0 / std::cos(std::abs(delta) / 2) - 1.0));
    footprint[k] = std::min(radius * std::tan(std::abs(delta) / 2), t_max);
  }

  auto push = [&](PathElement e, bool stop_before) {
    e.s0 = path.length_;
    e.stop_before = stop_before;
    path.length_ += e.length;
    path.elements_.push_back(e);
  };
  for (std::size_t i = 0; i + 1 < n; ++i) {
    PathElement line;
    line.length = std::max(0.0, seg_len[i] - footprint[i] - footprint[i + 1]);
    line.start = pts[i] + seg_dir[i] * footprint[i];
    line.dir = seg_dir[i];
    line.speed_cap = caps[i];
    push(line, i > 0 && sharp[i]);

    const std::size_t k = i + 1;
    if (k + 1 >= n || footprint[k] <= 0.0) continue;
    const double delta = std::abs(turn_angle[k]), turn = turn_angle[k] > 0 ? 1.0 : -1.0;
    const Vec2 a = pts[k] - seg_dir[i] * footprint[k], b = pts[k] + seg_dir[k] * footprint[k];
    const double blend_cap = std::min(caps[i], caps[k]);
    if (shape == BlendShape::kArc) {
      PathElement arc;
      arc.speed_cap = blend_cap;
      arc.kind = PathElement::Kind::kArc;
      arc.radius = footprint[k] / std::tan(delta / 2);
      arc.turn = turn;
      arc.length = arc.radius * delta;
      arc.start = a;
      arc.dir = seg_dir[i];
      arc.centre = a + left_of(arc.dir) * (turn * arc.radius);
      push(arc, false);
      continue;
    }
    // Clothoid pair: each half turns delta / 2 over length lc with curvature
    // rate c = delta / lc^2; the shape scales with lc, so solve lc from the
    // footprint: footprint = x(lc) + y(lc) tan(delta / 2) (symmetry about the bisector).
    const Vec2 unit = clothoid_point(delta, 1.0);  // lc = 1 mm
    const double lc = footprint[k] / (unit.x + unit.y * std::tan(delta / 2));
    PathElement in;
    in.speed_cap = blend_cap;
    in.kind = PathElement::Kind::kClothoid;
    in.turn = turn;
    in.length = lc;
    in.kappa_rate = delta / (lc * lc);
    in.anchor = in.start = a;
    in.anchor_dir = in.dir = seg_dir[i];
    push(in, false);
    PathElement out = in;
    out.leaving = true;
    out.anchor = b;
    out.anchor_dir = -seg_dir[k];
    out.start = in.point_at(lc);
    out.dir = in.tangent_at(lc);
    push(out, false);
  }
  return R::ok(std::move(path));
}

Path Path::joined(Vec2 start, std::span<const PathElement> lead, const Path& rest, Vec2 end,
                  bool cusp) {
  Path path;
  path.start_ = start;
  path.end_ = end;
  path.elements_.reserve(lead.size() + rest.elements_.size());
  for (PathElement e : lead) {
    e.s0 = path.length_;
    path.length_ += e.length;
    path.elements_.push_back(e);
  }
  const double offset = path.length_;
  for (std::size_t i = 0; i < rest.elements_.size(); ++i) {
    PathElement e = rest.elements_[i];
    e.s0 += offset;
    if (i == 0 && cusp && !lead.empty()) e.stop_before = true;
    path.elements_.push_back(e);
  }
  path.length_ += rest.length_;
  return path;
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
