#include "planning/smoothing.hpp"

#include <random>

namespace mecanum {
namespace {

std::vector<Vec2> greedy_shortcut(const ConfigurationSpace& cs, const std::vector<Vec2>& path) {
  std::vector<Vec2> out{path.front()};
  std::size_t i = 0;
  while (i + 1 < path.size()) {
    std::size_t j = path.size() - 1;
    while (j > i + 1 && !cs.segment_free(path[i], path[j])) --j;
    out.push_back(path[j]);
    i = j;
  }
  return out;
}

void drop_redundant(const ConfigurationSpace& cs, std::vector<Vec2>& path) {
  for (std::size_t i = 1; i + 1 < path.size();) {
    if (cs.segment_free(path[i - 1], path[i + 1]))
      path.erase(path.begin() + static_cast<long>(i));
    else
      ++i;
  }
}

/// Cuts every corner as deep as the free space allows: vertex v between u and
/// w becomes the two points v + t (u - v) and v + t (w - v) with the largest
/// free t (bisection). Repeated passes pull the path tight around obstacles.
bool cut_corners(const ConfigurationSpace& cs, std::vector<Vec2>& path, int bisection_steps) {
  bool improved = false;
  std::vector<Vec2> out{path.front()};
  for (std::size_t i = 1; i + 1 < path.size(); ++i) {
    const Vec2 u = out.back(), v = path[i], w = path[i + 1];
    double lo = 0.0, hi = 1.0;
    if (cs.segment_free(u, w)) {
      lo = 1.0;  // the corner vanishes
    } else {
      for (int k = 0; k < bisection_steps; ++k) {
        const double t = 0.5 * (lo + hi);
        (cs.segment_free(v + (u - v) * t, v + (w - v) * t) ? lo : hi) = t;
      }
    }
    const Vec2 a = v + (u - v) * lo, b = v + (w - v) * lo;
    if (lo <= 0.0 || (a - b).norm() >= (a - v).norm() + (v - b).norm() - 1e-6) {
      out.push_back(v);
      continue;
    }
    improved = true;
    if (lo < 1.0) {
      if ((a - u).norm() > 1e-9) out.push_back(a);
      out.push_back(b);
    }
  }
  out.push_back(path.back());
  path = std::move(out);
  return improved;
}

}  // namespace

std::vector<Vec2> shortcut_path(const ConfigurationSpace& cs, std::vector<Vec2> path,
                                const SmoothingOptions& o) {
  if (path.size() < 3) return path;
  path = greedy_shortcut(cs, path);
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::size_t it = 0; it < o.random_shortcuts && path.size() >= 3; ++it) {
    // Two points on different segments, each anywhere along its segment.
    const std::size_t segs = path.size() - 1;
    std::uniform_int_distribution<std::size_t> pick(0, segs - 1);
    std::size_t a = pick(rng), b = pick(rng);
    if (a == b) continue;
    if (a > b) std::swap(a, b);
    const double ta = u(rng), tb = u(rng);
    const Vec2 pa = path[a] + (path[a + 1] - path[a]) * ta;
    const Vec2 pb = path[b] + (path[b + 1] - path[b]) * tb;
    const double old_len = (path[a + 1] - pa).norm() + (pb - path[b]).norm() + [&] {
      double l = 0;
      for (std::size_t k = a + 1; k < b; ++k) l += (path[k + 1] - path[k]).norm();
      return l;
    }();
    if ((pb - pa).norm() >= old_len - 1e-9 || !cs.segment_free(pa, pb)) continue;
    std::vector<Vec2> next(path.begin(), path.begin() + static_cast<long>(a) + 1);
    if ((pa - path[a]).norm() > 1e-9) next.push_back(pa);
    if ((pb - path[b + 1]).norm() > 1e-9) next.push_back(pb);
    next.insert(next.end(), path.begin() + static_cast<long>(b) + 1, path.end());
    path = std::move(next);
  }
  drop_redundant(cs, path);
  return path;
}

std::vector<Vec2> tighten_path(const ConfigurationSpace& cs, std::vector<Vec2> path,
                               const SmoothingOptions& o) {
  // Corner cutting converges towards the locally shortest path; each pass is
  // bounded and stops once the length no longer drops by 0.1 mm.
  double len = 0;
  for (std::size_t k = 1; k < path.size(); ++k) len += (path[k] - path[k - 1]).norm();
  for (int pass = 0; pass < o.corner_passes; ++pass) {
    if (!cut_corners(cs, path, 12)) break;
    drop_redundant(cs, path);
    double now = 0;
    for (std::size_t k = 1; k < path.size(); ++k) now += (path[k] - path[k - 1]).norm();
    if (len - now < 0.1) break;
    len = now;
  }
  return path;
}

std::vector<Vec2> smooth_path(const ConfigurationSpace& cs, std::vector<Vec2> path,
                              const SmoothingOptions& o) {
  return tighten_path(cs, shortcut_path(cs, std::move(path), o), o);
}

}  // namespace mecanum
