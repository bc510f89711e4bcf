// mecanum plan: find a collision-free path through a scene.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli_util.hpp"
#include "commands.hpp"
#include "planning/clearance.hpp"
#include "planning/planner.hpp"
#include "report/scene_chart.hpp"

namespace mecanum::cli {
namespace {

struct PlanOptionsCli {
  std::string scene, plot;
  PlannerOptions planner;
  bool no_smooth = false;
};

constexpr int kExitNoPath = 3;

int run_plan(PlanOptionsCli o) {
  const auto scene = load_scene(o.scene);
  if (!scene) throw UsageError(scene.error());
  require_positive(o.planner.max_time, "--max-time");
  if (!(o.planner.step >= 0) || !std::isfinite(o.planner.step))
    throw UsageError(
        fmt::format("--step: must be a finite number of mm > 0 (0: the scene's default), got {}",
                    o.planner.step));
  if (!(o.planner.allowance >= 0) || !std::isfinite(o.planner.allowance))
    throw UsageError(
        fmt::format("--allowance: must be a finite number >= 0 mm, got {}", o.planner.allowance));
  o.planner.smooth = !o.no_smooth;
  o.planner.keep_tree = !o.plot.empty();
  const ConfigurationSpace space(*scene);
  const PlanResult r = plan({&space, scene->start.position(), scene->goal.position()}, o.planner);
  nlohmann::json j;
  j["planner"] = r.planner;
  if (r.status == PlanStatus::kInvalidInput || r.status == PlanStatus::kInvalidStart ||
      r.status == PlanStatus::kInvalidGoal) {
    throw UsageError(r.message);
  }
  if (!o.plot.empty()) {
    plot::Chart c = plot::scene_chart(
        *scene, space, fmt::format("{}: {} (seed {})", scene->name, r.planner, o.planner.seed));
    plot::Series tree("tree", plot::Rgba{0.6, 0.6, 0.6, 0.7});
    tree.width = 0.6;
    for (const auto& [a, b] : r.tree) {
      tree.x.insert(tree.x.end(), {a.x, b.x, NAN});
      tree.y.insert(tree.y.end(), {a.y, b.y, NAN});
    }
    c.series.insert(c.series.begin(), tree);
    if (!r.path.empty())  // too_narrow paths too: the plot shows where
      c.series.push_back(plot::polyline(
          fmt::format("path {:.0f} mm, clearance {:.1f} mm", r.length, r.min_clearance), r.path,
          plot::palette(0), 2.5));
    if (auto w = plot::save(o.plot, {c}, 1, 900, 700); !w) throw UsageError(w.error());
    std::fprintf(stderr, "plot written to %s\n", o.plot.c_str());
  }
  for (const auto& w : r.warnings) std::fprintf(stderr, "mecanum plan: warning: %s\n", w.c_str());
  // The margin and where it was reduced go with every answer that has a path.
  j["margin"] = r.margin;
  j["margin_source"] = scene->safety_margin_set ? "scene" : "default";
  j["margin_used"] = r.margin_used;
  j["margin_reduced"] = r.margin_reduced;
  if (!r.warnings.empty()) j["warnings"] = r.warnings;
  if (r.status == PlanStatus::kNoPath) {
    j["status"] = "no_path";
    j["iterations"] = r.iterations;
    j["time_us"] = r.total_time_us;
    std::printf("%s\n", j.dump().c_str());
    std::fprintf(stderr, "mecanum plan: %s\n", r.message.c_str());
    return kExitNoPath;
  }
  // ok, or too_narrow: a path exists but leaves less clearance than the
  // tracking error needs; printed so that it can be looked at, exit 3 so that
  // no script drives it.
  j["status"] = r.ok() ? "ok" : "too_narrow";
  nlohmann::json path = nlohmann::json::array();
  for (const Vec2& p : r.path) path.push_back({p.x, p.y});
  j["path"] = path;
  j["min_clearance"] = r.min_clearance;
  j["segment_clearance"] = r.segment_clearance;
  j["allowance"] = o.planner.allowance;
  nlohmann::json narrow = nlohmann::json::array();
  for (const auto& n : r.narrow)
    narrow.push_back({{"segments", {n.first_segment, n.last_segment}},
                      {"at", {n.where.x, n.where.y}},
                      {"clearance", n.clearance}});
  j["narrow"] = narrow;
  j["speed_caps"] = segment_speed_caps(r, scene->limits.v);
  j["blend_tolerance"] = safe_blend_tolerance(r, scene->blend_tolerance, o.planner.allowance);
  j["length"] = r.length;
  j["raw_length"] = r.raw_length;
  if (r.optimal_length > 0) j["optimal_length"] = r.optimal_length;
  j["time_us"] = r.time_us;
  j["smoothing_us"] = r.smoothing_us;
  j["iterations"] = r.iterations;
  j["step"] = o.planner.step > 0 ? o.planner.step : default_step(space);
  std::printf("%s\n", j.dump().c_str());
  if (!r.ok()) {
    std::fprintf(stderr, "mecanum plan: %s\n", r.message.c_str());
    return kExitNoPath;
  }
  return 0;
}

}  // namespace

Command add_plan(CLI::App& parent) {
  auto o = std::make_shared<PlanOptionsCli>();
  auto* app = parent.add_subcommand("plan", "Plan a collision-free path through a scene");
  app->add_option("--scene", o->scene, "scene file (YAML, docs/scene-format.md)")->required();
  app->add_option("--planner", o->planner.planner, "planning algorithm")
      ->check(CLI::IsMember(planner_names()))
      ->capture_default_str();
  app->add_option("--seed", o->planner.seed, "random seed")->capture_default_str();
  app->add_option("--max-time", o->planner.max_time, "wall-time budget, s")->capture_default_str();
  app->add_option("--max-iterations", o->planner.max_iterations, "iteration budget")
      ->capture_default_str();
  app->add_option("--step", o->planner.step,
                  "extension range of the sampling planners, mm (0: chosen from the scene, "
                  "docs/planning.md)")
      ->capture_default_str();
  app->add_flag("--no-smooth", o->no_smooth, "return the sampling planner's raw path");
  app->add_option("--allowance", o->planner.allowance,
                  "least clearance (mm) a path must leave to be driven; below it: too_narrow")
      ->capture_default_str();
  app->add_option("--plot", o->plot, "draw scene, tree and path to FILE (.svg or .png)");
  return {app, [o] { return run_plan(*o); }};
}

}  // namespace mecanum::cli
