#include "planning/centring.hpp"

#include <algorithm>
#include <cmath>

#include "planning/planner_util.hpp"

namespace mecanum {
namespace {

constexpr double kTiny = 1e-9;  ///< mm: below this, a clearance change is rounding

/// Repulsion at p: each obstacle feature (circle, polygon edge, polygon
/// vertex, workspace side) nearer than `target` pushes p away from its
/// nearest point by (target - clearance). Features, not whole polygons, so
/// that the two walls of a corridor made of one polygon both push; a vertex
/// only where both its edges' nearest point is that vertex, so no corner
/// pushes twice.
Vec2 repulsion(const ConfigurationSpace& cs, Vec2 p, double target) {
  Vec2 f{0, 0};
  auto push = [&](Vec2 nearest, double clearance) {
    if (clearance >= target) return;
    const Vec2 d = p - nearest;
    const double len = d.norm();
    if (len > kTiny) f += d * ((target - clearance) / len);
  };
  const double margin = cs.margin(), radius = cs.vehicle_radius();
  for (const auto& c : cs.circles()) {
    const double phys = c.radius - margin;  // obstacle radius + vehicle radius
    push(c.centre, (p - c.centre).norm() - phys);
  }
  for (const auto& poly : cs.polygons()) {
    const auto& v = poly.points;
    const std::size_t n = v.size();
    auto param = [&](std::size_t i) {  // projection of p on edge v[i] -> v[i + 1]
      const Vec2 e = v[(i + 1) % n] - v[i];
      return (p - v[i]).dot(e) / e.norm_sq();
    };
    for (std::size_t i = 0; i < n; ++i) {
      const double t = param(i);
      if (t > 0 && t < 1) {
        const Vec2 q = v[i] + (v[(i + 1) % n] - v[i]) * t;
        push(q, (p - q).norm() - radius);
      }
      if (t <= 0 && param((i + n - 1) % n) >= 1) push(v[i], (p - v[i]).norm() - radius);
    }
  }
  const Workspace& w = cs.workspace();
  push({w.xmin, p.y}, p.x - w.xmin);
  push({w.xmax, p.y}, w.xmax - p.x);
  push({p.x, w.ymin}, p.y - w.ymin);
  push({p.x, w.ymax}, w.ymax - p.y);
  return f;
}

std::vector<Vec2> densify(const std::vector<Vec2>& path, double spacing) {
  std::vector<Vec2> out{path.front()};
  for (std::size_t i = 1; i < path.size(); ++i) {
    const Vec2 a = path[i - 1], b = path[i];
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / spacing)));
    for (int k = 1; k <= n; ++k) out.push_back(a + (b - a) * (static_cast<double>(k) / n));
  }
  return out;
}

}  // namespace

std::vector<Vec2> centre_path(const ConfigurationSpace& cs, std::vector<Vec2> path,
                              const CentringOptions& o) {
  if (path.size() < 2 || !(o.target > 0) || !(o.spacing > 0)) return path;
  detail::Deadline deadline(o.max_time);
  std::vector<Vec2> p = densify(path, o.spacing);
  const double target = o.target, max_step = 0.5 * o.spacing;
  // seg[i]: clearance of p[i] -> p[i + 1]; vtx[i]: clearance of p[i].
  std::vector<double> seg(p.size() - 1), vtx(p.size());
  for (std::size_t i = 0; i + 1 < p.size(); ++i) seg[i] = cs.vehicle_clearance(p[i], p[i + 1]);
  for (std::size_t i = 0; i < p.size(); ++i) vtx[i] = cs.vehicle_clearance(p[i]);

  // Moves p[i] to q if that lowers neither adjacent segment's min(target,
  // clearance) below the old local minimum, nor the vertex's own clearance
  // (where it is below target).
  auto try_move = [&](std::size_t i, Vec2 q) {
    const double local = std::min(target, std::min(seg[i - 1], seg[i]));
    const double vq = cs.vehicle_clearance(q);
    if (vq < std::min(target, vtx[i]) - kTiny) return false;
    const double a = cs.vehicle_clearance(p[i - 1], q);
    if (a < local - kTiny) return false;
    const double b = cs.vehicle_clearance(q, p[i + 1]);
    if (b < local - kTiny) return false;
    p[i] = q, vtx[i] = vq, seg[i - 1] = a, seg[i] = b;
    return true;
  };

  for (int it = 0; it < o.iterations && !deadline.expired(); ++it) {
    double moved = 0;
    for (std::size_t i = 1; i + 1 < p.size(); ++i) {
      const Vec2 before = p[i];
      // Push: half the repulsion, which centres between two parallel walls in
      // one step (the pushes differ by twice the offset); shorter steps
      // (backtracking) where that overshoots.
      Vec2 step = repulsion(cs, p[i], target) * 0.5;
      if (const double len = step.norm(); len > max_step) step = step * (max_step / len);
      for (int k = 0; k < 4 && step.norm() > 1e-4; ++k, step = step * 0.5)
        if (try_move(i, p[i] + step)) break;
      // Pull: halfway towards the neighbours' midpoint (shortens, evens spacing).
      const Vec2 mid = (p[i - 1] + p[i + 1]) * 0.5;
      try_move(i, p[i] + (mid - p[i]) * 0.5);
      moved = std::max(moved, (p[i] - before).norm());
    }
    if (moved < 1e-3) break;
  }

  // Drop vertices whose neighbours' chord keeps what the vertex gave.
  std::vector<Vec2> out{p.front()};
  double last_seg = seg[0];  // clearance of out.back() -> p[i]
  for (std::size_t i = 1; i + 1 < p.size(); ++i) {
    const double chord = cs.vehicle_clearance(out.back(), p[i + 1]);
    const double keep =
        std::max(std::min(target, std::min(last_seg, seg[i])), std::min(target, vtx[i] - 0.5));
    if (chord >= keep - kTiny) {
      last_seg = chord;
      continue;
    }
    out.push_back(p[i]);
    last_seg = seg[i];
  }
  out.push_back(p.back());
  return out;
}

}  // namespace mecanum
