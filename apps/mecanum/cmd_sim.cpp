// mecanum sim: the main job against the lockstep simulation (fast, repeatable).
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <memory>

#include "cli_util.hpp"
#include "commands.hpp"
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
  const RunResult r = run_lockstep(world, opt);
  if (!r.trajectory) {
    std::fprintf(stderr, "mecanum sim: %s\n", r.message.c_str());
    return r.message.find("no path") != std::string::npos ? 3 : 5;
  }
  const auto& m = r.metrics;
  fmt::print("mecanum sim: scene '{}', seed {}{}: {}\n", scene->name, o.seed,
             o.ideal ? ", ideal" : "", r.message);
  fmt::print(
      "  final error {:.2f} mm / {:.4f} rad, tracking RMS {:.2f} mm (max {:.2f}), min clearance "
      "{:.0f} mm\n",
      m.final_position_error_mm, m.final_heading_error_rad, m.rms_tracking_error_mm,
      m.max_tracking_error_mm, m.min_clearance_mm);
  fmt::print("  {:.2f} s driven for {:.2f} s planned, {} tracker dropouts, {} outliers rejected\n",
             m.duration_s, m.planned_duration_s, m.tracker_dropouts, m.tracker_outliers);
  const std::string dir = o.report.empty() ? default_report_dir() : o.report;
  const Scene bare = [&] {
    Scene b = *scene;
    b.safety_margin = 0;
    return b;
  }();
  if (auto w =
          write_run_report(dir, *scene, ConfigurationSpace(bare), r.path, *r.trajectory, r.log, m);
      !w)
    throw UsageError(w.error());
  fmt::print("  report {}/\n", dir);
  return drive_status_exit_code(r.status);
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
