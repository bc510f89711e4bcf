// mecanum run: the scene's mission on the vehicle service with the lab's
// tracker and vehicle; ends at the goal (or a fault, or Ctrl-C) with a report.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <memory>

#include "cli_util.hpp"
#include "commands.hpp"
#include "service/lab_backend.hpp"
#include "session.hpp"

namespace mecanum::cli {
namespace {

struct RunCli {
  std::string scene, report, listen, planner = "visibility";
  service::LabConfig lab;
  bool legacy = false, no_sonars = false;
  double tol = service::EngineConfig{}.position_tolerance;
  double time_limit = 600.0;  ///< s: as `mecanum sim`'s
};

int run_run(RunCli o) {
  const auto scene = load_session_scene(o.scene, o.no_sonars);
  if (!scene) throw UsageError(scene.error());
  require_positive(o.lab.body_distance, "--body");
  require_positive(o.lab.body_tolerance, "--body-tol");
  require_positive(o.tol, "--tol");
  if (!o.listen.empty()) parse_listen(o.listen, "--listen");
  service::ServiceConfig cfg;
  cfg.engine.planner.planner = o.planner;
  cfg.engine.position_tolerance = o.tol;
  cfg.engine.link.legacy = o.legacy;
  check_time_limit(o.time_limit);
  cfg.engine.mission_time_limit = o.time_limit;
  auto backend = service::LabBackend::create(o.lab);
  if (!backend) {
    std::fprintf(stderr, "mecanum run: %s\n", backend.error().c_str());
    return 5;
  }
  install_signal_handlers();
  return run_session(
      *scene, std::move(backend).take(), cfg,
      {"run", {{scene->goal, {}}}, o.listen, o.report.empty() ? default_report_dir() : o.report});
}

}  // namespace

Command add_run(CLI::App& parent) {
  auto o = std::make_shared<RunCli>();
  auto* app = parent.add_subcommand(
      "run", "Drive the vehicle to the scene's goal with the tracker in the loop, then report");
  app->add_option("--scene", o->scene,
                  "scene file (its start is ignored: the tracker says where the vehicle is)")
      ->required();
  add_no_sonars_option(*app, o->no_sonars);
  app->add_option("--tracker", o->lab.tracker_url, "2dTracker base URL")->capture_default_str();
  app->add_option("--body", o->lab.body_distance, "marker distance of the vehicle's body, mm")
      ->capture_default_str();
  app->add_option("--body-tol", o->lab.body_tolerance,
                  "accepted deviation of the marker distance, mm")
      ->capture_default_str();
  app->add_option("--serial", o->lab.serial, "the vehicle's serial port")->capture_default_str();
  app->add_option("--baud", o->lab.baud, "baud rate")->capture_default_str();
  app->add_flag("--legacy", o->legacy, "the thesis' firmware: SPEED:RAD:OMEGA lines, no replies");
  app->add_option("--tol", o->tol, "goal position tolerance, mm (95 % bound after docking)")
      ->capture_default_str();
  app->add_option("--planner", o->planner, "path planner")
      ->check(CLI::IsMember(planner_names()))
      ->capture_default_str();
  add_time_limit_option(*app, o->time_limit);
  app->add_option("--listen", o->listen, "also serve the HTTP API on HOST:PORT");
  app->add_option("--report", o->report, "report directory (default reports/<timestamp>)");
  return {app, [o] { return run_run(*o); }};
}

}  // namespace mecanum::cli
