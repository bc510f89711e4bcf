#include "planning/rrt_connect.hpp"

#include "planning/planner_util.hpp"

namespace mecanum {
namespace {

enum class Extend { kTrapped, kAdvanced, kReached };

/// One step of `tree` towards q; the new node's index in `added`.
Extend extend(const ConfigurationSpace& cs, detail::Tree& tree, Vec2 q, double step,
              std::size_t& added) {
  const std::size_t n = tree.index.nearest(q);
  bool reached = false;
  const Vec2 next = detail::steer(tree.at(n), q, step, reached);
  if (!cs.segment_free(tree.at(n), next)) return Extend::kTrapped;
  added = tree.add(next, static_cast<std::int64_t>(n));
  return reached ? Extend::kReached : Extend::kAdvanced;
}

}  // namespace

void RrtConnectPlanner::solve(const PlanningProblem& pb, const PlannerOptions& o,
                              const TerminationCondition& stop, PlanResult& out) {
  const ConfigurationSpace& cs = *pb.space;
  detail::Deadline deadline(o.max_time, stop);
  detail::Sampler sampler(cs.workspace(), o.seed);
  detail::Tree* trees = trees_;
  trees[0].clear();
  trees[1].clear();
  out.path.clear();
  trees[0].add(pb.start, -1);
  trees[1].add(pb.goal, -1);
  int a = 0;  // the tree that extends this round; the other connects
  for (out.iterations = 0; out.iterations < o.max_iterations; ++out.iterations, a = 1 - a) {
    if (deadline.expired()) break;
    std::size_t na = 0;
    if (extend(cs, trees[a], sampler.sample(), o.step, na) == Extend::kTrapped) continue;
    const Vec2 target = trees[a].at(na);
    detail::Tree& b = trees[1 - a];
    std::size_t nb = 0;
    Extend e = Extend::kAdvanced;
    // Greedy connect, bounded: each step advances by `step` or reaches target.
    for (std::size_t guard = 0; e == Extend::kAdvanced && guard < o.max_iterations; ++guard)
      e = extend(cs, b, target, o.step, nb);
    if (e != Extend::kReached) continue;
    // The meeting point is node s of the start tree and node t of the goal
    // tree (the same position): root ... s, then t's parent ... goal.
    const std::size_t s = a == 0 ? na : nb, t = a == 0 ? nb : na;
    trees[0].append_from_root(s, out.path);
    trees[1].append_to_root(trees[1].parent[t], out.path);
    out.status = PlanStatus::kOk;
    break;
  }
  if (o.keep_tree) trees[0].edges(out.tree), trees[1].edges(out.tree);
  if (!out.ok()) out.message = "rrt-connect found no path within the budget";
}

}  // namespace mecanum
