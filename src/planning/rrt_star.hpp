#pragma once
#include "planning/planner.hpp"

namespace mecanum {

/// RRT* (Karaman & Frazzoli 2011), anytime: after the first solution it keeps
/// sampling, choosing the cheapest parent and rewiring neighbours, until the
/// iteration or time budget is spent; returns the best path found.
class RrtStarPlanner final : public Planner {
 public:
  [[nodiscard]] std::string_view name() const override { return "rrt-star"; }
  void solve(const PlanningProblem& problem, const PlannerOptions& options,
             PlanResult& out) const override;
};

}  // namespace mecanum
