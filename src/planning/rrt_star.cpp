#include "planning/rrt_star.hpp"

#include <cmath>
#include <limits>

#include "core/units.hpp"
#include "planning/planner_util.hpp"

namespace mecanum {

void RrtStarPlanner::solve(const PlanningProblem& pb, const PlannerOptions& o,
                           const TerminationCondition& stop, PlanResult& out) {
  const ConfigurationSpace& cs = *pb.space;
  detail::Deadline deadline(o.max_time, stop);
  const Workspace& ws = cs.workspace();
  // Rewiring radius gamma * sqrt(log n / n), gamma > 2 sqrt(1 + 1/d) sqrt(area / pi) for d = 2.
  const double area = (ws.xmax - ws.xmin) * (ws.ymax - ws.ymin);
  const double gamma = 2.0 * std::sqrt(1.5) * std::sqrt(area / kPi) * 1.1;
  detail::Sampler sampler(ws, o.seed);
  // Members, cleared but not freed: the storage of earlier solves is reused.
  detail::Tree& tree = tree_;
  tree.clear();
  out.path.clear();
  std::vector<double>& cost = cost_;
  cost.assign(1, 0.0);
  // Child lists are kept (with their capacity) and only emptied when a node
  // takes their slot again.
  auto& children = children_;
  children_used_ = 0;
  auto new_children = [&] {
    if (children_used_ == children.size()) children.emplace_back();
    children[children_used_++].clear();
  };
  new_children();
  tree.add(pb.start, -1);
  std::size_t best_node = 0;
  double best_cost = std::numeric_limits<double>::infinity();
  std::vector<std::size_t>&near = near_, &goal_nodes = goal_nodes_;
  goal_nodes.clear();

  // Lowers the cost of every descendant of node i by delta.
  auto propagate = [&](std::size_t i, double delta) {
    std::vector<std::size_t>& stack = stack_;
    stack.assign(1, i);
    while (!stack.empty()) {
      const std::size_t k = stack.back();
      stack.pop_back();
      for (std::size_t c : children[k]) {
        cost[c] -= delta;
        stack.push_back(c);
      }
    }
  };

  for (out.iterations = 0; out.iterations < o.max_iterations; ++out.iterations) {
    if (deadline.expired()) break;
    const Vec2 q = sampler.uniform() < o.goal_bias ? pb.goal : sampler.sample();
    const std::size_t n = tree.index.nearest(q);
    bool reached = false;
    const Vec2 x = detail::steer(tree.at(n), q, o.step, reached);
    if (!cs.segment_free(tree.at(n), x)) continue;
    const double count = static_cast<double>(tree.index.size()) + 1.0;
    const double radius = std::min(o.step, gamma * std::sqrt(std::log(count) / count));
    near.clear();
    tree.index.within(x, radius, near);
    // Cheapest collision-free parent among the neighbours (n is always valid).
    std::size_t parent = n;
    double c_min = cost[n] + (x - tree.at(n)).norm();
    for (std::size_t m : near) {
      const double c = cost[m] + (x - tree.at(m)).norm();
      if (c < c_min && m != n && cs.segment_free(tree.at(m), x)) parent = m, c_min = c;
    }
    const std::size_t k = tree.add(x, static_cast<std::int64_t>(parent));
    cost.push_back(c_min);
    new_children();
    children[parent].push_back(k);
    // Rewire: neighbours that become cheaper through the new node.
    for (std::size_t m : near) {
      if (m == parent) continue;
      const double c = c_min + (tree.at(m) - x).norm();
      if (c + 1e-9 < cost[m] && cs.segment_free(x, tree.at(m))) {
        auto& siblings = children[static_cast<std::size_t>(tree.parent[m])];
        std::erase(siblings, m);
        tree.parent[m] = static_cast<std::int64_t>(k);
        children[k].push_back(m);
        const double delta = cost[m] - c;
        cost[m] = c;
        propagate(m, delta);
      }
    }
    // Goal connection: remember every node that sees the goal.
    const double via = c_min + (pb.goal - x).norm();
    if ((via < best_cost || (pb.goal - x).norm() < radius) && cs.segment_free(x, pb.goal)) {
      if (!std::isfinite(best_cost)) out.time_us = deadline.elapsed_us();
      best_cost = std::min(best_cost, via);
      goal_nodes.push_back(k);
    }
  }
  // Rewiring lowers costs after the fact: pick the best goal connection now.
  for (std::size_t k : goal_nodes) {
    const double c = cost[k] + (pb.goal - tree.at(k)).norm();
    if (c <= best_cost) best_cost = c, best_node = k;
  }
  if (!goal_nodes.empty()) {
    tree.append_from_root(best_node, out.path);
    out.path.push_back(pb.goal);
    out.status = PlanStatus::kOk;
  } else {
    out.message = "rrt-star found no path within the budget";
  }
  if (o.keep_tree) tree.edges(out.tree);
}

}  // namespace mecanum
