#pragma once
#include "planning/planner.hpp"
#include "planning/planner_util.hpp"

namespace mecanum {

/// RRT* (Karaman & Frazzoli 2011), anytime: after the first solution it keeps
/// sampling, choosing the cheapest parent and rewiring neighbours, until the
/// iteration or time budget is spent; returns the best path found.
class RrtStarPlanner final : public Planner {
 public:
  [[nodiscard]] std::string_view name() const override { return "rrt-star"; }
  void solve(const PlanningProblem& problem, const PlannerOptions& options,
             const TerminationCondition& stop, PlanResult& out) override;

 private:
  detail::Tree tree_;  ///< kept between solves, with the scratch below (storage reuse)
  std::vector<double> cost_;
  std::vector<std::vector<std::size_t>> children_;
  std::size_t children_used_ = 0;  ///< children_[0, used) belong to the current tree
  std::vector<std::size_t> near_, goal_nodes_, stack_;
};

}  // namespace mecanum
