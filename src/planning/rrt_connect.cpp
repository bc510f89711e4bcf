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
                              PlanResult& out) const {
  const ConfigurationSpace& cs = *pb.space;
  detail::Deadline deadline(o.max_time);
  detail::Sampler sampler(cs.workspace(), o.seed);
  detail::Tree trees[2];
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
    std::vector<Vec2> from_a = trees[a].chain(na), from_b = b.chain(nb);
    // from_b ends at the shared point; drop it, reverse the rest onto from_a.
    std::vector<Vec2>& head = a == 0 ? from_a : from_b;
    std::vector<Vec2>& tail = a == 0 ? from_b : from_a;
    if (a == 0)
      tail.pop_back();
    else
      head.pop_back();
    out.path = head;
    out.path.insert(out.path.end(), tail.rbegin(), tail.rend());
    out.status = PlanStatus::kOk;
    break;
  }
  if (o.keep_tree) trees[0].edges(out.tree), trees[1].edges(out.tree);
  if (!out.ok()) out.message = "rrt-connect found no path within the budget";
}

}  // namespace mecanum
