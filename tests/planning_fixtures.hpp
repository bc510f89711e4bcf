#pragma once
// Random scenes and an independent exact path checker for planner tests.

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "core/units.hpp"
#include "planning/cspace.hpp"
#include "planning/scene.hpp"

namespace mecanum::testing {

/// Independent oracle (does not use planning/geometry.hpp): smallest distance
/// from segment ab to the obstacle, minus its inflation; > 0 means clear.
inline double seg_point_dist(Vec2 a, Vec2 b, Vec2 p) {
  const Vec2 d = b - a;
  const double l2 = d.dot(d);
  double t = l2 == 0 ? 0 : (p - a).dot(d) / l2;
  t = t < 0 ? 0 : (t > 1 ? 1 : t);
  const Vec2 q = a + d * t;
  return std::sqrt((q - p).dot(q - p));
}

inline bool proper_cross(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  auto s = [](Vec2 p, Vec2 q, Vec2 r) {
    return (q.x - p.x) * (r.y - p.y) - (q.y - p.y) * (r.x - p.x);
  };
  return (s(a, b, c) > 0) != (s(a, b, d) > 0) && (s(c, d, a) > 0) != (s(c, d, b) > 0);
}

inline bool inside_winding(Vec2 p, const std::vector<Vec2>& poly) {
  double total = 0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vec2 a = poly[i] - p, b = poly[(i + 1) % poly.size()] - p;
    total += std::atan2(a.x * b.y - a.y * b.x, a.x * b.x + a.y * b.y);
  }
  return std::abs(total) > kPi;
}

/// Clearance of the segment against the scene (obstacle distance - inflation); workspace not
/// included.
inline double segment_clearance_oracle(const Scene& s, Vec2 a, Vec2 b) {
  const double infl = s.vehicle_radius + s.safety_margin;
  double best = 1e300;
  for (const auto& o : s.obstacles) {
    if (const auto* c = std::get_if<CircleObstacle>(&o)) {
      best = std::min(best, seg_point_dist(a, b, c->centre) - c->r - infl);
      continue;
    }
    const auto& pts = std::get<PolygonObstacle>(o).points;
    double d = 1e300;
    if (inside_winding(a, pts) || inside_winding(b, pts)) d = 0;
    for (std::size_t i = 0; i < pts.size() && d > 0; ++i) {
      const Vec2 p = pts[i], q = pts[(i + 1) % pts.size()];
      if (proper_cross(a, b, p, q)) d = 0;
      d = std::min({d, seg_point_dist(a, b, p), seg_point_dist(a, b, q), seg_point_dist(p, q, a),
                    seg_point_dist(p, q, b)});
    }
    best = std::min(best, d - infl);
  }
  return best;
}

/// Inside the box shrunk by `shrink` on every side.
/// Independent oracle of ConfigurationSpace::vehicle_clearance at a point:
/// distance to every circle and polygon edge minus the vehicle radius (minus
/// the radius alone when inside a polygon), and the distance to the border.
inline double vehicle_clearance_oracle(const Scene& s, Vec2 p) {
  const Workspace& w = s.workspace;
  double best =
      std::min(std::min(p.x - w.xmin, w.xmax - p.x), std::min(p.y - w.ymin, w.ymax - p.y));
  for (const auto& o : s.obstacles) {
    if (const auto* c = std::get_if<CircleObstacle>(&o)) {
      best =
          std::min(best, std::sqrt((p - c->centre).dot(p - c->centre)) - c->r - s.vehicle_radius);
      continue;
    }
    const auto& pts = std::get<PolygonObstacle>(o).points;
    double d = 1e300;
    for (std::size_t i = 0; i < pts.size(); ++i)
      d = std::min(d, seg_point_dist(pts[i], pts[(i + 1) % pts.size()], p));
    if (inside_winding(p, pts)) d = 0;
    best = std::min(best, d - s.vehicle_radius);
  }
  return best;
}

/// Brute force along segment ab: the least oracle clearance over samples at
/// most `step` mm apart. Clearance is 1-Lipschitz, so the exact minimum lies
/// within step / 2 below this.
inline double sampled_segment_clearance(const Scene& s, Vec2 a, Vec2 b, double step = 1.0) {
  const double len = std::sqrt((b - a).dot(b - a));
  const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
  double best = 1e300;
  for (int k = 0; k <= n; ++k)
    best = std::min(best, vehicle_clearance_oracle(s, a + (b - a) * (static_cast<double>(k) / n)));
  return best;
}

inline bool inside_box(const Workspace& w, Vec2 p, double shrink = 0) {
  return p.x >= w.xmin + shrink && p.x <= w.xmax - shrink && p.y >= w.ymin + shrink &&
         p.y <= w.ymax - shrink;
}

/// Star-shaped random polygon (convex or not) around c.
inline PolygonObstacle random_polygon(std::mt19937_64& rng, Vec2 c, double size) {
  std::uniform_real_distribution<double> u(0.35, 1.0);
  std::uniform_int_distribution<int> nv(3, 8);
  const int n = nv(rng);
  PolygonObstacle p;
  for (int i = 0; i < n; ++i) {
    const double a = kTwoPi * i / n, r = size * u(rng);
    p.points.push_back(c + Vec2{std::cos(a), std::sin(a)} * r);
  }
  if (rng() % 2) std::reverse(p.points.begin(), p.points.end());  // either orientation
  return p;
}

enum class SceneKind { kOpen, kNarrow, kBlocked };

/// A random scene with free start and goal. kNarrow: a wall of circles across
/// the hall with one gap a few mm wider than the vehicle; kBlocked: no gap.
inline Scene random_scene(std::uint64_t seed, SceneKind kind) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(-1500, 1500), uy(-1000, 1000), ur(60, 250),
      uv(100, 300);
  Scene s;
  s.name = "random-" + std::to_string(seed);
  s.workspace = {-1500, 1500, -1000, 1000};
  s.vehicle_radius = uv(rng);
  s.safety_margin = rng() % 3 == 0 ? 20.0 : 0.0;
  const double infl = s.vehicle_radius + s.safety_margin;
  if (kind != SceneKind::kOpen) {
    // Wall at x = 0 from bottom to top; pitch small enough to overlap when inflated.
    const double r = 60, pitch = 1.5 * (r + infl);
    const double gap_y = std::uniform_real_distribution<double>(-500, 500)(rng);
    const double gap = 2 * (r + infl) + 5 + 50 * std::uniform_real_distribution<double>(0, 1)(rng);
    for (double y = -1000 - r; y < 1000 + pitch; y += pitch) {  // covers the whole height
      if (kind == SceneKind::kNarrow && std::abs(y - gap_y) < gap / 2) continue;
      s.obstacles.emplace_back(CircleObstacle{{0, y}, r});
    }
    if (kind == SceneKind::kNarrow) {  // exact gap: two circles whose inflated discs leave 5..55 mm
      s.obstacles.emplace_back(CircleObstacle{{0, gap_y - gap / 2}, r});
      s.obstacles.emplace_back(CircleObstacle{{0, gap_y + gap / 2}, r});
    }
  }
  const int circles = static_cast<int>(rng() % 6), polys = static_cast<int>(rng() % 3);
  for (int i = 0; i < circles; ++i)
    s.obstacles.emplace_back(CircleObstacle{{ux(rng), uy(rng)}, ur(rng)});
  for (int i = 0; i < polys; ++i)
    s.obstacles.emplace_back(random_polygon(rng, {ux(rng), uy(rng)}, 1.5 * ur(rng)));
  const ConfigurationSpace cs(s);
  auto free_point = [&](double xlo, double xhi) {
    std::uniform_real_distribution<double> x(xlo, xhi);
    for (int i = 0; i < 100000; ++i) {
      const Vec2 p{x(rng), uy(rng)};
      if (cs.point_free(p)) return p;
    }
    return Vec2{NAN, NAN};
  };
  const Vec2 a = free_point(-1500, -200), b = free_point(200, 1500);
  s.start = {a.x, a.y, 0};
  s.goal = {b.x, b.y, 0};
  return s;
}

}  // namespace mecanum::testing
