// mecanum sim: the main job against the lockstep simulation (fast, repeatable).
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <memory>

#include "cli_util.hpp"
#include "commands.hpp"
#include "drive_ui.hpp"
#include "runtime/lockstep_run.hpp"

namespace mecanum::cli {
namespace {

struct SimCli {
  std::string scene, report, planner = "visibility";
  std::uint64_t seed = 1;
  bool ideal = false;
};

int run_sim(const SimCli& o) {
  const auto scene = load_scene(o.scene);
  if (!scene) throw UsageError(scene.error());
  sim::WorldConfig cfg = o.ideal ? sim::WorldConfig::ideal_world(o.seed) : sim::WorldConfig{};
  cfg.seed = o.seed;
  sim::LockstepWorld world(*scene, cfg);
  RunOptions opt;
  opt.planner.planner = o.planner;
  opt.planner.seed = o.seed;
  fmt::print("mecanum sim: scene '{}', seed {}{}, lockstep simulation\n", scene->name, o.seed,
             o.ideal ? ", ideal" : "");
  const RunResult r = run_lockstep(world, opt);
  return finish_run(*scene, r, o.report.empty() ? default_report_dir() : o.report);
}

}  // namespace

Command add_sim(CLI::App& parent) {
  auto o = std::make_shared<SimCli>();
  auto* app = parent.add_subcommand(
      "sim", "Run the main job against the lockstep simulation and write a report");
  app->add_option("--scene", o->scene, "scene file")->required();
  app->add_option("--seed", o->seed, "random seed (noise, slip, link, planner)")
      ->capture_default_str();
  app->add_flag("--ideal", o->ideal, "no noise, latency or slip");
  app->add_option("--report", o->report, "report directory (default reports/<timestamp>)");
  app->add_option("--planner", o->planner, "path planner")
      ->check(CLI::IsMember(planner_names()))
      ->capture_default_str();
  return {app, [o] { return run_sim(*o); }};
}

}  // namespace mecanum::cli
