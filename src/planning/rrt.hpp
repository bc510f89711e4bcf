#pragma once
#include "planning/planner.hpp"

namespace mecanum {

/// The thesis' RRT, bounded and seeded (see rrt.cpp).
class RrtPlanner final : public Planner {
 public:
  [[nodiscard]] std::string_view name() const override { return "rrt"; }
  void solve(const PlanningProblem& problem, const PlannerOptions& options,
             PlanResult& out) const override;
};

}  // namespace mecanum
