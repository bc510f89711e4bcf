#include "planning/planner.hpp"

#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "planning/centring.hpp"
#include "planning/clearance.hpp"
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

namespace {

/// The requested planner in the given space: validation, the direct line,
/// search, smoothing. No margin policy, no clearance.
PlanResult plan_in_space(const PlanningProblem& pb, const PlannerOptions& o) {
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
      !(o.goal_bias >= 0 && o.goal_bias <= 1) || !(o.allowance >= 0) ||
      !std::isfinite(o.allowance)) {
    out.status = PlanStatus::kInvalidInput;
    out.message =
        "planner options out of range (step > 0, max_time > 0, 0 <= goal_bias <= 1, "
        "allowance >= 0)";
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

/// The exact planner at margin m: a path, or false (blocked, or start or goal
/// within the margin, or out of time).
bool exact_at(const ConfigurationSpace& base, double m, Vec2 start, Vec2 goal,
              const PlannerOptions& o, PlanResult& r) {
  const ConfigurationSpace cs = base.with_margin(m);
  r = PlanResult{};
  r.planner = "visibility";
  if (!cs.point_free(start) || !cs.point_free(goal)) return false;
  if (cs.segment_free(start, goal)) {
    r.path = {start, goal};
    r.status = PlanStatus::kOk;
    return true;
  }
  VisibilityPlanner{}.solve({&cs, start, goal}, o, r);
  return r.ok();
}

/// The margin policy when the full margin leaves no path: the largest margin
/// that does (bisection with the exact planner; feasibility only shrinks as
/// the margin grows), then the band centres that path where it is narrow.
void reduce_margin(const PlanningProblem& pb, const PlannerOptions& o, PlanResult& out) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const auto end =
      t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.max_time));
  auto left = [&] { return std::chrono::duration<double>(end - Clock::now()).count(); };
  const ConfigurationSpace& cs = *pb.space;
  const ConfigurationSpace zero = cs.with_margin(0.0);
  // Physically blocked start or goal: report that (depth without the margin).
  if (const auto why = zero.explain(pb.start); !why.empty()) {
    out.status = PlanStatus::kInvalidStart;
    out.message = "start " + why;
    return;
  }
  if (const auto why = zero.explain(pb.goal); !why.empty()) {
    out.status = PlanStatus::kInvalidGoal;
    out.message = "goal " + why;
    return;
  }
  PlannerOptions vo = o;
  vo.keep_tree = false;
  vo.max_time = std::max(1e-3, left());
  PlanResult best, r;
  if (!exact_at(cs, 0.0, pb.start, pb.goal, vo, best)) {
    out.status = PlanStatus::kNoPath;
    out.message = "no path, even without the safety margin: " +
                  (best.message.empty() ? out.message : best.message);
    return;
  }
  const std::size_t iterations = out.iterations + best.iterations;
  vo.max_time = std::max(1e-3, left());
  // Unless the exact planner itself just failed with the full margin: did a
  // sampling planner only run out of budget?
  const bool exact_failed = o.planner == "visibility" && out.status == PlanStatus::kNoPath;
  if (!exact_failed && exact_at(cs, cs.margin(), pb.start, pb.goal, vo, r)) {
    // The requested sampling planner ran out of budget, but the margin fits.
    const std::string why = out.message;
    out = std::move(r);
    out.iterations += iterations;
    out.raw_length = path_length(out.path);
    out.margin_used = cs.margin();
    out.warnings.push_back(fmt::format(
        "{}: {}; the exact visibility planner found a path with the full margin", o.planner, why));
    return;
  }
  double lo = 0.0, hi = cs.margin();
  for (int k = 0; k < 20 && hi - lo > 0.01 && left() > 0; ++k) {
    const double mid = 0.5 * (lo + hi);
    vo.max_time = std::max(1e-3, left());
    if (exact_at(cs, mid, pb.start, pb.goal, vo, r)) {
      lo = mid;
      best = std::move(r);
    } else {
      hi = mid;
    }
  }
  out = std::move(best);
  out.iterations += iterations;
  out.raw_length = path_length(out.path);
  out.margin_used = lo;
  out.margin_reduced = true;
  out.optimal_length = 0.0;  // the optimum at margin lo; the centred path is another
  CentringOptions co;
  // A millimetre above the margin: the band approaches its target from below,
  // so it ends at the margin, not just short of it.
  co.target = cs.margin() + 1.0;
  co.max_time = std::max(1e-3, left());
  out.path = centre_path(cs, std::move(out.path), co);
}

}  // namespace

PlanResult plan(const PlanningProblem& pb, const PlannerOptions& o) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  PlanResult out = plan_in_space(pb, o);
  if (out.status == PlanStatus::kInvalidInput) return out;
  const ConfigurationSpace& cs = *pb.space;
  const bool blocked = out.status == PlanStatus::kNoPath ||
                       out.status == PlanStatus::kInvalidStart ||
                       out.status == PlanStatus::kInvalidGoal;
  if (o.reduce_margin && blocked && cs.margin() > 0) {
    const std::string requested = out.planner;
    reduce_margin(pb, o, out);
    if (!out.ok()) out.planner = requested;  // the failure is the requested planner's
    if (out.time_us == 0.0)
      out.time_us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
  }
  out.margin = cs.margin();
  if (!out.margin_reduced) out.margin_used = cs.margin();
  if (out.ok()) {
    out.length = path_length(out.path);
    annotate_clearance(cs, o.allowance, out);
  }
  out.total_time_us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
  return out;
}

}  // namespace mecanum
