#include "planning/centring.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "planning/planner_util.hpp"

namespace mecanum {
namespace {

constexpr double kTiny = 1e-9;  ///< mm: below this, a clearance change is rounding

/// Direction in which p's clearance grows: the gradients (unit vectors away
/// from the nearest point) of the obstacle features (circle, polygon edge,
/// polygon vertex, workspace side) nearer than `target`, weighted by a soft
/// minimum (features within a few `kSoft` of the nearest count). Ascending it
/// reaches the point of maximal clearance, where the pushes of opposite sides
/// balance; a plain sum of pushes would balance elsewhere when three features
/// are near. Features, not whole polygons, so that both walls of a corridor
/// made of one polygon count; a vertex only where both its edges' nearest
/// point is that vertex, so no corner counts twice. `nearest` gets the least
/// clearance.
Vec2 ascent(const ConfigurationSpace& cs, Vec2 p, double target, double& nearest) {
  constexpr double kSoft = 1.0;  // mm
  struct Feature {
    Vec2 away;
    double clearance;
  };
  Feature f[64];
  std::size_t n = 0;
  nearest = std::numeric_limits<double>::infinity();
  Vec2 far{0, 0};  // features beyond the 64 kept: summed unweighted (rare)
  auto add = [&](Vec2 from, double clearance) {
    nearest = std::min(nearest, clearance);
    if (clearance >= target) return;
    const Vec2 d = p - from;
    const double len = d.norm();
    if (len <= kTiny) return;
    if (n < 64)
      f[n++] = {d / len, clearance};
    else
      far += d / len;
  };
  const double margin = cs.margin(), radius = cs.vehicle_radius();
  for (const auto& c : cs.circles()) add(c.centre, (p - c.centre).norm() - (c.radius - margin));
  for (const auto& poly : cs.polygons()) {
    const auto& v = poly.points;
    const std::size_t m = v.size();
    auto param = [&](std::size_t i) {  // projection of p on edge v[i] -> v[i + 1]
      const Vec2 e = v[(i + 1) % m] - v[i];
      return (p - v[i]).dot(e) / e.norm_sq();
    };
    for (std::size_t i = 0; i < m; ++i) {
      const double t = param(i);
      if (t > 0 && t < 1) {
        const Vec2 q = v[i] + (v[(i + 1) % m] - v[i]) * t;
        add(q, (p - q).norm() - radius);
      }
      if (t <= 0 && param((i + m - 1) % m) >= 1) add(v[i], (p - v[i]).norm() - radius);
    }
  }
  const Workspace& w = cs.workspace();
  add({w.xmin, p.y}, p.x - w.xmin);
  add({w.xmax, p.y}, w.xmax - p.x);
  add({p.x, w.ymin}, p.y - w.ymin);
  add({p.x, w.ymax}, w.ymax - p.y);
  Vec2 g = far * std::exp(-(target - nearest) / kSoft);
  for (std::size_t k = 0; k < n; ++k)
    g += f[k].away * std::exp(-(f[k].clearance - nearest) / kSoft);
  return g;
}

/// Band vertices at most `spacing` apart, but no more than kMaxVertices in
/// all: a hall of kilometres gets a coarser band, not an unbounded one.
constexpr double kMaxVertices = 20000;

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
  double total = 0;
  for (std::size_t i = 1; i < path.size(); ++i) total += (path[i] - path[i - 1]).norm();
  if (!std::isfinite(total)) return path;
  const double spacing = std::max(o.spacing, total / kMaxVertices);
  std::vector<Vec2> p = densify(path, spacing);
  const double target = o.target, max_step = 0.5 * spacing;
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

  // Only vertices that may still move are visited: those next to one that
  // moved in the last sweep (a vertex that cannot move stays put until a
  // neighbour does), so late sweeps cost only the moving front.
  std::vector<char> active(p.size(), 1), next(p.size(), 0);
  bool out_of_time = false;
  for (int it = 0; it < o.iterations && !out_of_time; ++it) {
    bool any = false;
    std::fill(next.begin(), next.end(), 0);
    for (std::size_t i = 1; i + 1 < p.size(); ++i) {
      if (!active[i]) continue;
      if ((out_of_time = deadline.expired())) break;  // reads the clock every 32 vertices
      const Vec2 before = p[i];
      // Push: across the path (along it is the pull's business), up the
      // clearance, by half the deficit first and shorter where that
      // overshoots (backtracking): geometric convergence to the target, or
      // to the middle where the target does not fit.
      const Vec2 chord = p[i + 1] - p[i - 1];
      if (vtx[i] < target && chord.norm() > kTiny) {
        double nearest = 0;
        const Vec2 g = ascent(cs, p[i], target, nearest);
        const Vec2 normal = Vec2{-chord.y, chord.x} / chord.norm();
        const double gn = g.dot(normal);
        if (nearest < target && std::abs(gn) > 1e-9) {
          const Vec2 dir = normal * (gn > 0 ? 1.0 : -1.0);
          double len = std::min(max_step, 0.5 * (target - nearest));
          for (int k = 0; k < 8 && len > 1e-4; ++k, len *= 0.5)
            if (cs.vehicle_clearance(p[i] + dir * len) > vtx[i] + 1e-7 &&
                try_move(i, p[i] + dir * len))
              break;
        }
      }
      // Pull: halfway towards the neighbours' midpoint (shortens, evens spacing).
      const Vec2 mid = (p[i - 1] + p[i + 1]) * 0.5;
      if ((mid - p[i]).norm() > 1e-3) try_move(i, p[i] + (mid - p[i]) * 0.5);
      if ((p[i] - before).norm() > 1e-2) {
        next[i - 1] = next[i] = next[i + 1] = 1;
        any = true;
      }
    }
    if (!any) break;
    active.swap(next);
  }

  // Drop vertices whose neighbours' chord keeps what the vertex gave.
  std::vector<Vec2> out{p.front()};
  double last_seg = seg[0];  // clearance of out.back() -> p[i]
  for (std::size_t i = 1; i + 1 < p.size(); ++i) {
    const double chord = cs.vehicle_clearance(out.back(), p[i + 1]);
    // A vertex where the path doubles back (turn > 90 degrees) is a leftover
    // of the band, never needed for centring: only the safety bound applies.
    const bool reversal = (p[i] - out.back()).dot(p[i + 1] - p[i]) < 0;
    const double keep = std::max(
        std::min(target, std::min(last_seg, seg[i])),
        reversal ? -std::numeric_limits<double>::infinity() : std::min(target, vtx[i] - 0.5));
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
