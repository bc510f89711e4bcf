#pragma once
#include "planning/planner.hpp"
#include "planning/planner_util.hpp"

namespace mecanum {

/// The thesis' RRT, bounded and seeded (see rrt.cpp).
class RrtPlanner final : public Planner {
 public:
  [[nodiscard]] std::string_view name() const override { return "rrt"; }
  void solve(const PlanningProblem& problem, const PlannerOptions& options,
             const TerminationCondition& stop, PlanResult& out) override;

 private:
  detail::Tree tree_;  ///< kept between solves (storage reuse)
};

}  // namespace mecanum
