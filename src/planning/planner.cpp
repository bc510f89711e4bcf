#include "planning/planner.hpp"

#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "planning/rrt.hpp"
#include "planning/rrt_connect.hpp"
#include "planning/rrt_star.hpp"
#include "planning/smoothing.hpp"
#include "planning/visibility.hpp"

namespace mecanum {

std::unique_ptr<Planner> make_planner(std::string_view name) {
  if (name == "rrt") return std::make_unique<RrtPlanner>();
  if (name == "rrt-connect") return std::make_unique<RrtConnectPlanner>();
  if (name == "rrt-star") return std::make_unique<RrtStarPlanner>();
  if (name == "visibility") return std::make_unique<VisibilityPlanner>();
  return nullptr;
}

std::vector<std::string> planner_names() {
  return {"rrt", "rrt-connect", "rrt-star", "visibility"};
}

double path_length(const std::vector<Vec2>& path) {
  double l = 0;
  for (std::size_t i = 1; i < path.size(); ++i) l += (path[i] - path[i - 1]).norm();
  return l;
}

PlanResult plan(const PlanningProblem& pb, const PlannerOptions& o) {
  PlanResult out;
  out.planner = o.planner;
  const auto planner = make_planner(o.planner);
  if (!planner || pb.space == nullptr) {
    out.status = PlanStatus::kInvalidInput;
    out.message = planner
                      ? "no configuration space given"
                      : fmt::format("unknown planner '{}' (rrt, rrt-connect, rrt-star, visibility)",
                                    o.planner);
    return out;
  }
  if (!(o.step > 0) || !std::isfinite(o.step) || !(o.max_time > 0) ||
      !(o.goal_bias >= 0 && o.goal_bias <= 1)) {
    out.status = PlanStatus::kInvalidInput;
    out.message = "planner options out of range (step > 0, max_time > 0, 0 <= goal_bias <= 1)";
    return out;
  }
  if (const auto why = pb.space->explain(pb.start); !why.empty()) {
    out.status = PlanStatus::kInvalidStart;
    out.message = "start " + why;
    return out;
  }
  if (const auto why = pb.space->explain(pb.goal); !why.empty()) {
    out.status = PlanStatus::kInvalidGoal;
    out.message = "goal " + why;
    return out;
  }
  using Clock = std::chrono::steady_clock;
  auto us = [](Clock::duration d) { return std::chrono::duration<double, std::micro>(d).count(); };
  const auto t0 = Clock::now();
  if (pb.space->segment_free(pb.start, pb.goal)) {
    // Every planner starts with the direct test (the thesis' RRT did too):
    // the straight line is the optimum, nothing to search or smooth.
    out.path = {pb.start, pb.goal};
    out.optimal_length = (pb.goal - pb.start).norm();
    out.status = PlanStatus::kOk;
  } else {
    planner->solve(pb, o, out);
  }
  const auto t1 = Clock::now();
  if (out.time_us == 0.0) out.time_us = us(t1 - t0);  // planners that stop at their first solution
  const bool sampling = o.planner != "visibility";
  if (out.ok() && sampling && o.smooth) {
    out.raw_length = path_length(out.path);
    const SmoothingOptions so{o.seed, o.smoothing_iterations};
    std::vector<Vec2> best = shortcut_path(*pb.space, std::move(out.path), so);
    const bool restartable = o.planner == "rrt" || o.planner == "rrt-connect";
    const auto budget_end =
        t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.max_time));
    for (std::size_t k = 1; restartable && k < o.attempts && Clock::now() < budget_end; ++k) {
      PlannerOptions ok = o;
      ok.seed = o.seed + 0x9E3779B97F4A7C15ull * k;  // decorrelated seeds, still deterministic
      ok.keep_tree = false;
      PlanResult r;
      planner->solve(pb, ok, r);
      out.iterations += r.iterations;
      if (!r.ok()) continue;
      auto cand = shortcut_path(*pb.space, std::move(r.path), {ok.seed, o.smoothing_iterations});
      if (path_length(cand) < path_length(best)) best = std::move(cand);
    }
    out.path = tighten_path(*pb.space, std::move(best), so);
  } else if (out.ok()) {
    out.raw_length = path_length(out.path);
  }
  if (out.ok()) out.length = path_length(out.path);
  const auto t2 = Clock::now();
  out.smoothing_us = us(t2 - t1);
  out.total_time_us = us(t2 - t0);
  return out;
}

}  // namespace mecanum
