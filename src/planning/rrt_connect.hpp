#pragma once
#include "planning/planner.hpp"
#include "planning/planner_util.hpp"

namespace mecanum {

/// Bidirectional RRT (Kuffner & LaValle 2000): one tree from each end, each
/// extension of one tree followed by a greedy connect of the other.
class RrtConnectPlanner final : public Planner {
 public:
  [[nodiscard]] std::string_view name() const override { return "rrt-connect"; }
  void solve(const PlanningProblem& problem, const PlannerOptions& options,
             const TerminationCondition& stop, PlanResult& out) override;

 private:
  detail::Tree trees_[2];  ///< kept between solves (storage reuse)
};

}  // namespace mecanum
