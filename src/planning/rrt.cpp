// The thesis' RRT (DIGEST 7), kept faithful where it is sound: direct
// start-goal test first (done by plan() for every planner), integer uniform samples, nearest node,
// a step of exactly `step` towards the sample, goal-connect test after every accepted node. Added:
// a collision test of each extension segment (the thesis only tested the new node), a k-d tree for
// the nearest node, a seed, and bounds.
#include <cmath>

#include "planning/planner_util.hpp"
#include "planning/rrt.hpp"

namespace mecanum {

void RrtPlanner::solve(const PlanningProblem& pb, const PlannerOptions& o,
                       const TerminationCondition& stop, PlanResult& out) {
  const ConfigurationSpace& cs = *pb.space;
  detail::Deadline deadline(o.max_time, stop);
  const Workspace& ws = cs.workspace();
  std::mt19937_64 rng(o.seed);
  std::uniform_int_distribution<long> sx(static_cast<long>(std::ceil(ws.xmin)),
                                         static_cast<long>(std::floor(ws.xmax)));
  std::uniform_int_distribution<long> sy(static_cast<long>(std::ceil(ws.ymin)),
                                         static_cast<long>(std::floor(ws.ymax)));
  detail::Tree& tree = tree_;
  tree.clear();
  out.path.clear();
  tree.add(pb.start, -1);
  for (out.iterations = 0; out.iterations < o.max_iterations; ++out.iterations) {
    if (deadline.expired()) break;
    const Vec2 q{static_cast<double>(sx(rng)), static_cast<double>(sy(rng))};
    const std::size_t n = tree.index.nearest(q);
    const Vec2 from = tree.at(n), d = q - from;
    const double len = d.norm();
    if (len == 0.0) continue;
    const Vec2 next = from + d * (o.step / len);  // exactly one step, even past the sample
    if (!cs.segment_free(from, next)) continue;
    const std::size_t k = tree.add(next, static_cast<std::int64_t>(n));
    if (cs.segment_free(next, pb.goal)) {
      tree.append_from_root(k, out.path);
      out.path.push_back(pb.goal);
      out.status = PlanStatus::kOk;
      break;
    }
  }
  if (o.keep_tree) tree.edges(out.tree);
  if (!out.ok()) out.message = "rrt found no path within the budget";
}

}  // namespace mecanum
