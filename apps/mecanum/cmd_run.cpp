// mecanum run: plan, build the trajectory, drive the vehicle with the tracker in the loop, report.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <memory>

#include "cli_util.hpp"
#include "commands.hpp"
#include "drive_ui.hpp"

namespace mecanum::cli {
namespace {

std::atomic<bool> g_abort{false};
void on_signal(int) {
  g_abort = true;
}

struct RunCli {
  std::string scene, report;
  RealtimeOptions rt;
};

int run_run(RunCli o) {
  const auto scene = load_scene(o.scene);
  if (!scene) throw UsageError(scene.error());
  require_positive(o.rt.run.body_distance, "--body");
  require_positive(o.rt.body_tolerance, "--tol");
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  fmt::print("mecanum run: scene '{}', tracker {}, vehicle {} at {} baud{}\n", scene->name,
             o.rt.tracker_url, o.rt.serial, o.rt.baud, o.rt.legacy ? " (legacy lines)" : "");
  const RunResult r = run_realtime(*scene, o.rt, g_abort, status_line());
  return finish_run(*scene, r, o.report.empty() ? default_report_dir() : o.report);
}

}  // namespace

Command add_run(CLI::App& parent) {
  auto o = std::make_shared<RunCli>();
  auto* app = parent.add_subcommand(
      "run", "Drive the vehicle to the scene's goal with the tracker in the loop");
  app->add_option("--scene", o->scene,
                  "scene file (its start is ignored: the tracker says where the vehicle is)")
      ->required();
  app->add_option("--tracker", o->rt.tracker_url, "2dTracker base URL")->capture_default_str();
  app->add_option("--body", o->rt.run.body_distance, "marker distance of the vehicle's body, mm")
      ->capture_default_str();
  app->add_option("--tol", o->rt.body_tolerance, "accepted deviation of the marker distance, mm")
      ->capture_default_str();
  app->add_option("--serial", o->rt.serial, "the vehicle's serial port")->capture_default_str();
  app->add_option("--baud", o->rt.baud, "baud rate")->capture_default_str();
  app->add_flag("--legacy", o->rt.legacy, "the thesis' firmware: SPEED:RAD:OMEGA lines");
  app->add_flag("--hold", o->rt.run.drive.hold, "keep holding the goal until Ctrl-C");
  app->add_option("--planner", o->rt.run.planner.planner, "path planner")
      ->check(CLI::IsMember(planner_names()))
      ->capture_default_str();
  app->add_option("--report", o->report, "report directory (default reports/<timestamp>)");
  return {app, [o] { return run_run(*o); }};
}

}  // namespace mecanum::cli
