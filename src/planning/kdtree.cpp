#include "planning/kdtree.hpp"

#include <limits>

namespace mecanum {
namespace {
double coord(Vec2 p, int axis) {
  return axis == 0 ? p.x : p.y;
}
}  // namespace

std::size_t KdTree2::insert(Vec2 p) {
  const auto idx = static_cast<std::int32_t>(nodes_.size());
  if (nodes_.empty()) {
    nodes_.push_back({p, {-1, -1}, 0});
    return 0;
  }
  std::int32_t cur = 0;
  while (true) {
    Node& n = nodes_[static_cast<std::size_t>(cur)];
    const int side = coord(p, n.axis) < coord(n.p, n.axis) ? 0 : 1;
    if (n.child[side] < 0) {
      n.child[side] = idx;
      const auto axis = static_cast<std::uint8_t>(1 - n.axis);
      nodes_.push_back({p, {-1, -1}, axis});
      return static_cast<std::size_t>(idx);
    }
    cur = n.child[side];
  }
}

std::size_t KdTree2::nearest(Vec2 q) const {
  if (nodes_.size() <= kLinearScan) {  // small trees: a straight scan has no overhead
    std::size_t best = 0;
    double best_d2 = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < nodes_.size(); ++i) {
      const double d2 = (nodes_[i].p - q).norm_sq();
      if (d2 < best_d2) best_d2 = d2, best = i;
    }
    return best;
  }
  // Depth-first with pruning: visit the near side first, the far side only if
  // the splitting line is closer than the best distance so far.
  std::size_t best = 0;
  double best_d2 = std::numeric_limits<double>::infinity();
  struct Item {
    std::int32_t node;
    double plane_d2;  // squared distance from q to the region's splitting line
  };
  thread_local std::vector<Item> stack;  // scratch, reused across queries
  stack.clear();
  stack.push_back({0, 0.0});
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    if (it.plane_d2 >= best_d2) continue;
    const Node& n = nodes_[static_cast<std::size_t>(it.node)];
    const double d2 = (n.p - q).norm_sq();
    if (d2 < best_d2) best_d2 = d2, best = static_cast<std::size_t>(it.node);
    const double diff = coord(q, n.axis) - coord(n.p, n.axis);
    const int near = diff < 0 ? 0 : 1;
    if (n.child[1 - near] >= 0) stack.push_back({n.child[1 - near], diff * diff});
    if (n.child[near] >= 0) stack.push_back({n.child[near], 0.0});
  }
  return best;
}

void KdTree2::within(Vec2 q, double r, std::vector<std::size_t>& out) const {
  if (nodes_.empty()) return;
  const double r2 = r * r;
  thread_local std::vector<std::int32_t> stack;  // scratch, reused across queries
  stack.clear();
  stack.push_back(0);
  while (!stack.empty()) {
    const auto idx = static_cast<std::size_t>(stack.back());
    const Node& n = nodes_[idx];
    stack.pop_back();
    if ((n.p - q).norm_sq() <= r2) out.push_back(idx);
    const double diff = coord(q, n.axis) - coord(n.p, n.axis);
    if (n.child[0] >= 0 && diff < r) stack.push_back(n.child[0]);
    if (n.child[1] >= 0 && diff >= -r) stack.push_back(n.child[1]);
  }
}

}  // namespace mecanum
