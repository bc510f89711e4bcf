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

/// Empties r for another solve, keeping every buffer's storage.
void reset(PlanResult& r) {
  r.status = PlanStatus::kNoPath;
  r.message.clear();
  r.planner.clear();
  r.path.clear();
  r.length = r.raw_length = r.optimal_length = 0.0;
  r.iterations = 0;
  r.time_us = r.smoothing_us = r.total_time_us = 0.0;
  r.tree.clear();
  r.margin = r.margin_used = r.min_clearance = 0.0;
  r.margin_reduced = false;
  r.segment_clearance.clear();
  r.narrow.clear();
  r.warnings.clear();
}

}  // namespace

struct PlanContext::Impl {
  RrtPlanner rrt;
  RrtConnectPlanner rrt_connect;
  RrtStarPlanner rrt_star;
  VisibilityPlanner visibility;
  Smoother smoother;
  std::vector<Vec2> best;
  PlanResult attempt;  ///< the further searches' results

  Planner* find(std::string_view name) {
    if (name == "rrt") return &rrt;
    if (name == "rrt-connect") return &rrt_connect;
    if (name == "rrt-star") return &rrt_star;
    if (name == "visibility") return &visibility;
    return nullptr;
  }
  void plan_in_space(const PlanningProblem& pb, const PlannerOptions& o,
                     const TerminationCondition& stop, PlanResult& out);
  void reduce_margin(const PlanningProblem& pb, const PlannerOptions& o,
                     const TerminationCondition& stop, PlanResult& out);
  void plan(const PlanningProblem& pb, const PlannerOptions& o, const TerminationCondition& stop,
            PlanResult& out);
};

PlanContext::PlanContext() : impl_(std::make_unique<Impl>()) {}
PlanContext::~PlanContext() = default;
PlanContext::PlanContext(PlanContext&&) noexcept = default;
PlanContext& PlanContext::operator=(PlanContext&&) noexcept = default;

void PlanContext::plan(const PlanningProblem& problem, const PlannerOptions& options,
                       PlanResult& out, const TerminationCondition& stop) {
  impl_->plan(problem, options, stop, out);
}

double default_step(const ConfigurationSpace& space) {
  return space.default_step();
}

/// The requested planner in the given space: validation, the direct line,
/// search, smoothing. No margin policy, no clearance.
void PlanContext::Impl::plan_in_space(const PlanningProblem& pb, const PlannerOptions& opt,
                                      const TerminationCondition& stop, PlanResult& out) {
  reset(out);
  out.planner = opt.planner;
  Planner* const planner = find(opt.planner);
  if (!planner || pb.space == nullptr) {
    out.status = PlanStatus::kInvalidInput;
    out.message = planner
                      ? "no configuration space given"
                      : fmt::format("unknown planner '{}' (rrt, rrt-connect, rrt-star, visibility)",
                                    opt.planner);
    return;
  }
  if (!(opt.step >= 0) || !std::isfinite(opt.step) || !(opt.max_time > 0) ||
      !(opt.goal_bias >= 0 && opt.goal_bias <= 1) || !(opt.allowance >= 0) ||
      !std::isfinite(opt.allowance)) {
    out.status = PlanStatus::kInvalidInput;
    out.message =
        "planner options out of range (step >= 0, max_time > 0, 0 <= goal_bias <= 1, "
        "allowance >= 0)";
    return;
  }
  if (const auto why = pb.space->explain(pb.start); !why.empty()) {
    out.status = PlanStatus::kInvalidStart;
    out.message = "start " + why;
    return;
  }
  if (const auto why = pb.space->explain(pb.goal); !why.empty()) {
    out.status = PlanStatus::kInvalidGoal;
    out.message = "goal " + why;
    return;
  }
  // The planner name fits the string's small buffer: this copy allocates nothing.
  PlannerOptions o = opt;
  if (o.step == 0) o.step = pb.space->default_step();
  using Clock = std::chrono::steady_clock;
  auto us = [](Clock::duration d) { return std::chrono::duration<double, std::micro>(d).count(); };
  const auto t0 = Clock::now();
  if (pb.space->segment_free(pb.start, pb.goal)) {
    // Every planner starts with the direct test (the thesis' RRT did too):
    // the straight line is the optimum, nothing to search or smooth.
    out.path.push_back(pb.start);
    out.path.push_back(pb.goal);
    out.optimal_length = (pb.goal - pb.start).norm();
    out.status = PlanStatus::kOk;
  } else {
    planner->solve(pb, o, stop, out);
    if (!out.ok() && stop()) out.message = out.planner + " was cancelled by its caller";
  }
  const auto t1 = Clock::now();
  if (out.time_us == 0.0) out.time_us = us(t1 - t0);  // planners that stop at their first solution
  const bool sampling = planner != &visibility;
  if (out.ok() && sampling && o.smooth && out.path.size() > 2) {
    out.raw_length = path_length(out.path);
    const SmoothingOptions so{o.seed, o.smoothing_iterations};
    best.assign(out.path.begin(), out.path.end());
    smoother.shortcut(*pb.space, best, so);
    double best_len = path_length(best);
    const bool restartable = planner == &rrt || planner == &rrt_connect;
    const auto budget_end =
        t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.max_time));
    for (std::size_t k = 1; restartable && k < o.attempts && Clock::now() < budget_end && !stop();
         ++k) {
      PlannerOptions ok = o;
      ok.seed = o.seed + 0x9E3779B97F4A7C15ull * k;  // decorrelated seeds, still deterministic
      // With the scene's default step, each further search halves it: long
      // steps are fast but can favour one side of an obstacle in every seed
      // (demo-hall: 3 of 30 searches at 1549 mm find the shorter side, 18 of
      // 30 at 300 mm), so more searches at the same step would not help.
      if (opt.step == 0)
        ok.step = o.step / static_cast<double>(std::size_t{1} << std::min<std::size_t>(k, 8));
      ok.keep_tree = false;
      reset(attempt);
      planner->solve(pb, ok, stop, attempt);
      out.iterations += attempt.iterations;
      if (!attempt.ok()) continue;
      smoother.shortcut(*pb.space, attempt.path, {ok.seed, o.smoothing_iterations});
      if (const double l = path_length(attempt.path); l < best_len) {
        best.assign(attempt.path.begin(), attempt.path.end());  // copied: each keeps its storage
        best_len = l;
      }
    }
    smoother.tighten(*pb.space, best, so);
    out.path.assign(best.begin(), best.end());
  } else if (out.ok()) {
    out.raw_length = path_length(out.path);
  }
  if (out.ok()) out.length = path_length(out.path);
  const auto t2 = Clock::now();
  out.smoothing_us = us(t2 - t1);
  out.total_time_us = us(t2 - t0);
}

namespace {

/// The exact planner at margin m: a path, or false (blocked, or start or goal
/// within the margin, or out of time).
bool exact_at(VisibilityPlanner& vis, const PlanningProblem& pb, double m, const PlannerOptions& o,
              const TerminationCondition& stop, PlanResult& r) {
  const ConfigurationSpace cs = pb.space->with_margin(m);
  r = PlanResult{};
  r.planner = "visibility";
  if (!cs.point_free(pb.start) || !cs.point_free(pb.goal)) return false;
  if (cs.segment_free(pb.start, pb.goal)) {
    r.path = {pb.start, pb.goal};
    r.status = PlanStatus::kOk;
    return true;
  }
  PlanningProblem at_m = pb;
  at_m.space = &cs;
  vis.solve(at_m, o, stop, r);
  return r.ok();
}

}  // namespace

/// The margin policy when the full margin leaves no path: the largest margin
/// that does (bisection with the exact planner; feasibility only shrinks as
/// the margin grows), then the band centres that path where it is narrow.
void PlanContext::Impl::reduce_margin(const PlanningProblem& pb, const PlannerOptions& o,
                                      const TerminationCondition& stop, PlanResult& out) {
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
  if (!exact_at(visibility, pb, 0.0, vo, stop, best)) {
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
  if (!exact_failed && exact_at(visibility, pb, cs.margin(), vo, stop, r)) {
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
  for (int k = 0; k < 20 && hi - lo > 0.01 && left() > 0 && !stop(); ++k) {
    const double mid = 0.5 * (lo + hi);
    vo.max_time = std::max(1e-3, left());
    if (exact_at(visibility, pb, mid, vo, stop, r)) {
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

void PlanContext::Impl::plan(const PlanningProblem& pb, const PlannerOptions& o,
                             const TerminationCondition& stop, PlanResult& out) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  plan_in_space(pb, o, stop, out);
  if (out.status == PlanStatus::kInvalidInput) return;
  const ConfigurationSpace& cs = *pb.space;
  const bool blocked = out.status == PlanStatus::kNoPath ||
                       out.status == PlanStatus::kInvalidStart ||
                       out.status == PlanStatus::kInvalidGoal;
  // A cancelled search is not a blocked margin: answer at once.
  if (o.reduce_margin && blocked && cs.margin() > 0 && !stop()) {
    const std::string requested = out.planner;
    reduce_margin(pb, o, stop, out);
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
}

PlanResult plan(const PlanningProblem& problem, const PlannerOptions& options,
                const TerminationCondition& stop) {
  // One context per thread, kept: callers of plan() (the service plans every
  // leg with it, on its worker) reuse the trees and buffers too instead of
  // freeing ~160 KiB per call, which shrank and regrew the heap each time.
  // A reused context gives the same answers as a fresh one (tested).
  thread_local PlanContext ctx;
  PlanResult out;
  ctx.plan(problem, options, out, stop);
  return out;
}

}  // namespace mecanum
