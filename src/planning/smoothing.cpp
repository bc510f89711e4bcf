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
    if (cs.segment_free(path[i - 1], path[i + 1])) path.erase(path.begin() + static_cast<long>(i));
    else ++i;
  }
}

}  // namespace

std::vector<Vec2> smooth_path(const ConfigurationSpace& cs, std::vector<Vec2> path,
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
    const double old_len = (path[a + 1] - pa).norm() + (pb - path[b]).norm() +
                           [&] {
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

}  // namespace mecanum
