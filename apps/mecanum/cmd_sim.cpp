// mecanum sim: the scene's mission on the vehicle service against the
// simulated lab in this process, as fast as the CPU allows (or at --speed).
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <memory>
#include <optional>

#include "cli_util.hpp"
#include "commands.hpp"
#include "session.hpp"
#include "sim/sim_backend.hpp"

namespace mecanum::cli {
namespace {

struct SimCli {
  std::string scene, report, listen, planner = "visibility", controller = "ours", firmware;
  std::uint64_t seed = 1;
  bool ideal = false, no_sonars = false;
  double speed = 0;
  std::optional<double> tol;
  double blocked_timeout = 60.0;
  /// s: a mission in a lab hall takes a minute at most, and a blocked way ends one after
  /// --blocked-timeout (60 s): ten minutes are far beyond both
  double time_limit = 600.0;
  /// The loop's gains, for measuring a design against the defaults (docs/control.md).
  std::optional<double> kp, ki, lead;
};

int run_sim(const SimCli& o) {
  const auto scene = load_session_scene(o.scene, o.no_sonars);
  if (!scene) throw UsageError(scene.error());
  if (o.tol) require_positive(*o.tol, "--tol");
  if (o.speed < 0 || o.speed > 1000)
    throw UsageError("--speed: must be 0 (as fast as possible) .. 1000");
  if (!o.listen.empty()) parse_listen(o.listen, "--listen");
  sim::WorldConfig w = o.ideal ? sim::WorldConfig::ideal_world(o.seed) : sim::WorldConfig{};
  w.seed = o.seed;
  require_firmware(o.firmware);
  w.vehicle.firmware_elf = o.firmware;
  service::ServiceConfig cfg;
  cfg.engine.planner.planner = o.planner;
  cfg.engine.planner.seed = o.seed;
  if (!(o.blocked_timeout > 0) || o.blocked_timeout > 86400)
    throw UsageError("--blocked-timeout: must be > 0 and <= 86400 s");
  cfg.engine.blocked_timeout = o.blocked_timeout;
  check_time_limit(o.time_limit);
  cfg.engine.mission_time_limit = o.time_limit;
  cfg.engine.controller = o.controller;
  if (o.controller == "thesis") {
    // The thesis holds the goal with its P loop: stage 1's tolerances (it has no docking).
    cfg.engine.position_tolerance = 5.0;
    cfg.engine.heading_tolerance = 0.01;
  }
  if (o.tol) cfg.engine.position_tolerance = *o.tol;
  // As fast as possible: the mission starts at the tick after start-up whatever the wall
  // clock did meanwhile (repeatable runs against the scene's moving obstacles).
  cfg.hold_while_idle = o.speed == 0;
  if (o.kp) require_positive(*o.kp, "--kp");
  if (o.ki) require_positive(*o.ki, "--ki", true);
  if (o.lead) require_positive(*o.lead, "--lead", true);
  if (o.kp) cfg.engine.gains.kp = *o.kp;
  if (o.ki) cfg.engine.ki = *o.ki;
  if (o.lead) cfg.engine.feedforward_lead = *o.lead;
  install_signal_handlers();
  return run_session(
      *scene, std::make_unique<sim::SimBackend>(*scene, w, o.speed > 0 ? o.speed : 1e9), cfg,
      {"sim", {{scene->goal, {}}}, o.listen, o.report.empty() ? default_report_dir() : o.report});
}

}  // namespace

Command add_sim(CLI::App& parent) {
  auto o = std::make_shared<SimCli>();
  auto* app = parent.add_subcommand(
      "sim", "Drive the scene's goal in the simulated lab (fast, repeatable) and write a report");
  app->add_option("--scene", o->scene, "scene file")->required();
  app->add_option("--seed", o->seed, "random seed (noise, slip, link, planner)")
      ->capture_default_str();
  app->add_flag("--ideal", o->ideal, "no noise, latency or slip");
  add_firmware_option(*app, o->firmware);
  add_no_sonars_option(*app, o->no_sonars);
  app->add_option("--speed", o->speed, "simulated seconds per wall second (0: as fast as possible)")
      ->capture_default_str();
  app->add_option("--listen", o->listen, "also serve the HTTP API on HOST:PORT");
  app->add_option("--report", o->report, "report directory (default reports/<timestamp>)");
  app->add_option("--tol", o->tol,
                  fmt::format("goal position tolerance, mm (default {}: the 95 % bound after "
                              "docking; 5 with --controller thesis)",
                              service::EngineConfig{}.position_tolerance));
  add_time_limit_option(*app, o->time_limit);
  app->add_option("--blocked-timeout", o->blocked_timeout,
                  "s the way may stay blocked by obstacles before the mission fails (exit 6)")
      ->capture_default_str();
  app->add_option("--controller", o->controller,
                  "trajectory follower: ours, or the thesis' design as a baseline "
                  "(docs/control.md)")
      ->check(CLI::IsMember({"ours", "thesis"}))
      ->capture_default_str();
  const service::EngineConfig defaults;
  app->add_option("--kp", o->kp,
                  fmt::format("ours: position gain, 1/s (default {})", defaults.gains.kp));
  app->add_option("--ki", o->ki,
                  fmt::format("ours: integral gain while moving, 1/s^2 (default {})", defaults.ki));
  app->add_option(
      "--lead", o->lead,
      fmt::format("ours: feed-forward lead, s (default {})", defaults.feedforward_lead));
  app->add_option("--planner", o->planner, "path planner")
      ->check(CLI::IsMember(planner_names()))
      ->capture_default_str();
  return {app, [o] { return run_sim(*o); }};
}

}  // namespace mecanum::cli
