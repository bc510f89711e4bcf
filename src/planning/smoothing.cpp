#include "planning/smoothing.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace mecanum {
namespace {

void drop_redundant(const ConfigurationSpace& cs, std::vector<Vec2>& path) {
  for (std::size_t i = 1; i + 1 < path.size();) {
    if (cs.segment_free(path[i - 1], path[i + 1]))
      path.erase(path.begin() + static_cast<long>(i));
    else
      ++i;
  }
}

double length_of(const std::vector<Vec2>& path) {
  double l = 0;
  for (std::size_t k = 1; k < path.size(); ++k) l += (path[k] - path[k - 1]).norm();
  return l;
}

}  // namespace

void Smoother::greedy(const ConfigurationSpace& cs, std::vector<Vec2>& path) {
  buf_.clear();
  buf_.push_back(path.front());
  std::size_t i = 0;
  while (i + 1 < path.size()) {
    std::size_t j = path.size() - 1;
    while (j > i + 1 && !cs.segment_free(path[i], path[j])) --j;
    buf_.push_back(path[j]);
    i = j;
  }
  // Copied back, not swapped: each buffer keeps its own storage, so the
  // caller's capacity only ever grows and steady state allocates nothing.
  path.assign(buf_.begin(), buf_.end());
}

/// Cuts every corner as deep as the free space allows: vertex v between u and
/// w becomes the two points v + t (u - v) and v + t (w - v) with the largest
/// free t (bisection). Repeated passes pull the path tight around obstacles.
bool Smoother::cut_corners(const ConfigurationSpace& cs, std::vector<Vec2>& path,
                           int bisection_steps) {
  bool improved = false;
  auto& out = buf_;
  out.clear();
  out.push_back(path.front());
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
  path.assign(out.begin(), out.end());
  return improved;
}

void Smoother::shortcut(const ConfigurationSpace& cs, std::vector<Vec2>& path,
                        const SmoothingOptions& o) {
  if (path.size() < 3) return;
  greedy(cs, path);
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
    buf_.assign(path.begin(), path.begin() + static_cast<long>(a) + 1);
    if ((pa - path[a]).norm() > 1e-9) buf_.push_back(pa);
    if ((pb - path[b + 1]).norm() > 1e-9) buf_.push_back(pb);
    buf_.insert(buf_.end(), path.begin() + static_cast<long>(b) + 1, path.end());
    path.assign(buf_.begin(), buf_.end());
  }
  drop_redundant(cs, path);
}

void Smoother::tighten(const ConfigurationSpace& cs, std::vector<Vec2>& path,
                       const SmoothingOptions& o) {
  // Corner cutting converges towards the locally shortest path; each pass is
  // bounded and stops once the length no longer drops by 0.1 mm. After the
  // shortcuts the path is within ~1 % of its local optimum,
  // and later passes mostly split vertices around arcs for fractions of a
  // millimetre while every pass costs ~13 collision tests per corner: hence
  // few passes by default (docs/planning.md).
  double len = length_of(path);
  for (int pass = 0; pass < o.corner_passes; ++pass) {
    if (!cut_corners(cs, path, 12)) break;
    drop_redundant(cs, path);
    const double now = length_of(path);
    if (len - now < 0.1) break;
    len = now;
  }
}

std::vector<Vec2> shortcut_path(const ConfigurationSpace& cs, std::vector<Vec2> path,
                                const SmoothingOptions& o) {
  Smoother s;
  s.shortcut(cs, path, o);
  return path;
}

std::vector<Vec2> tighten_path(const ConfigurationSpace& cs, std::vector<Vec2> path,
                               const SmoothingOptions& o) {
  Smoother s;
  s.tighten(cs, path, o);
  return path;
}

std::vector<Vec2> smooth_path(const ConfigurationSpace& cs, std::vector<Vec2> path,
                              const SmoothingOptions& o) {
  Smoother s;
  s.shortcut(cs, path, o);
  s.tighten(cs, path, o);
  return path;
}

}  // namespace mecanum
