// mecanum serve: the vehicle service — holds the vehicle for hours, takes
// missions over the HTTP API while it drives (docs/api.md), and writes the
// report of the whole session when SIGINT or SIGTERM stops it.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <memory>

#include "cli_util.hpp"
#include "commands.hpp"
#include "service/lab_backend.hpp"
#include "session.hpp"
#include "sim/sim_backend.hpp"

namespace mecanum::cli {
namespace {

struct ServeCli {
  std::string scene, report, scene_out, listen = "127.0.0.1:8080", planner = "visibility";
  bool sim = false, ideal = false, legacy = false;
  std::uint64_t seed = 1;
  double speed = 1.0, body = 0, tol = 5.0;
  service::LabConfig lab;
};

int run_serve(ServeCli o) {
  const auto scene = load_scene(o.scene);
  if (!scene) throw UsageError(scene.error());
  require_positive(o.tol, "--tol");
  parse_listen(o.listen, "--listen");
  service::ServiceConfig cfg;
  cfg.engine.position_tolerance = o.tol;
  cfg.engine.planner.planner = o.planner;
  cfg.engine.planner.seed = o.seed;
  cfg.engine.link.legacy = o.legacy;
  std::unique_ptr<service::VehicleBackend> backend;
  if (o.sim) {
    if (!(o.speed > 0 && o.speed <= 1000)) throw UsageError("--speed: must be in (0, 1000]");
    sim::WorldConfig w = o.ideal ? sim::WorldConfig::ideal_world(o.seed) : sim::WorldConfig{};
    w.seed = o.seed;
    backend = std::make_unique<sim::SimBackend>(*scene, w, o.speed);
  } else {
    if (o.lab.tracker_url.empty() || o.body <= 0 || o.lab.serial.empty())
      throw UsageError("without --sim, --tracker URL, --body DIST and --serial DEV are required");
    o.lab.body_distance = o.body;
    auto b = service::LabBackend::create(o.lab);
    if (!b) throw UsageError(b.error());
    backend = std::move(b).take();
  }
  install_signal_handlers();
  return run_session(
      *scene, std::move(backend), cfg,
      {"serve", {}, o.listen, o.report.empty() ? default_report_dir() : o.report, o.scene_out});
}

}  // namespace

Command add_serve(CLI::App& parent) {
  auto o = std::make_shared<ServeCli>();
  o->lab.tracker_url.clear();
  o->lab.serial.clear();
  auto* app = parent.add_subcommand(
      "serve",
      "The vehicle service: missions over the HTTP API until SIGINT/SIGTERM, then a report");
  app->add_option("--scene", o->scene, "scene file")->required();
  auto* sim = app->add_flag("--sim", o->sim, "the simulated lab in this process");
  app->add_option("--seed", o->seed, "random seed (simulation, planner)")->capture_default_str();
  app->add_flag("--ideal", o->ideal, "simulation without noise, latency or slip");
  app->add_option("--speed", o->speed, "simulated seconds per wall-clock second")
      ->capture_default_str();
  auto* tracker = app->add_option("--tracker", o->lab.tracker_url, "2dTracker URL (lab)");
  app->add_option("--body", o->body, "mm between the vehicle's markers (lab)");
  auto* serial = app->add_option("--serial", o->lab.serial, "vehicle serial port (lab)");
  app->add_option("--baud", o->lab.baud, "serial baud rate")->capture_default_str();
  app->add_flag("--legacy", o->legacy, "the thesis' firmware: SPEED:RAD:OMEGA lines, no replies");
  app->add_option("--listen", o->listen, "HOST:PORT of the HTTP API")->capture_default_str();
  app->add_option("--report", o->report, "report directory (default reports/<timestamp>)");
  app->add_option("--scene-out", o->scene_out,
                  "where the console's \"save scene\" writes the scene with its virtual obstacles");
  app->add_option("--tol", o->tol, "goal position tolerance, mm")->capture_default_str();
  app->add_option("--planner", o->planner, "path planner")
      ->check(CLI::IsMember(planner_names()))
      ->capture_default_str();
  sim->excludes(tracker)->excludes(serial);
  return {app, [o] { return run_serve(*o); }};
}

}  // namespace mecanum::cli
