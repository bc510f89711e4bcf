// mecanum plan: find a collision-free path through a scene.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli_util.hpp"
#include "commands.hpp"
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
    if (r.ok())
      c.series.push_back(
          plot::polyline(fmt::format("path {:.0f} mm", r.length), r.path, plot::palette(0), 2.5));
    if (auto w = plot::save(o.plot, {c}, 1, 900, 700); !w) throw UsageError(w.error());
    std::fprintf(stderr, "plot written to %s\n", o.plot.c_str());
  }
  if (!r.ok()) {
    j["status"] = "no_path";
    j["iterations"] = r.iterations;
    j["time_us"] = r.total_time_us;
    std::printf("%s\n", j.dump().c_str());
    std::fprintf(stderr, "mecanum plan: %s\n", r.message.c_str());
    return kExitNoPath;
  }
  j["status"] = "ok";
  nlohmann::json path = nlohmann::json::array();
  for (const Vec2& p : r.path) path.push_back({p.x, p.y});
  j["path"] = path;
  j["length"] = r.length;
  j["raw_length"] = r.raw_length;
  if (r.optimal_length > 0) j["optimal_length"] = r.optimal_length;
  j["time_us"] = r.time_us;
  j["smoothing_us"] = r.smoothing_us;
  j["iterations"] = r.iterations;
  std::printf("%s\n", j.dump().c_str());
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
  app->add_flag("--no-smooth", o->no_smooth, "return the sampling planner's raw path");
  app->add_option("--plot", o->plot, "draw scene, tree and path to FILE (.svg or .png)");
  return {app, [o] { return run_plan(*o); }};
}

}  // namespace mecanum::cli
