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
  std::string scene, report, scene_out, listen = "127.0.0.1:8080", planner = "visibility", firmware;
  bool sim = false, ideal = false, legacy = false;
  std::uint64_t seed = 1;
  double speed = 1.0, body = 0, tol = service::EngineConfig{}.position_tolerance;
  service::LabConfig lab;
  // VDA 5050 (docs/vda5050.md)
  std::string vda_url, manufacturer = "mecanum", serial, vda_version = "2.1", interface_name,
                       map_id = "hall";
  double vda_state_period = 30.0, vda_visualization_period = 0.1;
  bool no_sonars = false;
};

int run_serve(ServeCli o) {
  const auto scene = load_session_scene(o.scene, o.no_sonars);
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
    require_firmware(o.firmware);
    w.vehicle.firmware_elf = o.firmware;
    backend = std::make_unique<sim::SimBackend>(*scene, w, o.speed);
  } else {
    if (!o.firmware.empty())
      throw UsageError("--firmware needs --sim (it is the simulated vehicle's)");
    if (o.lab.tracker_url.empty() || o.body <= 0 || o.lab.serial.empty())
      throw UsageError("without --sim, --tracker URL, --body DIST and --serial DEV are required");
    o.lab.body_distance = o.body;
    auto b = service::LabBackend::create(o.lab);
    if (!b) throw UsageError(b.error());
    backend = std::move(b).take();
  }
  std::optional<vda5050::AdapterConfig> vda;
  if (!o.vda_url.empty()) {
    auto cfg = vda5050::adapter_config(o.vda_url, o.vda_version, o.manufacturer, o.map_id);
    if (!cfg) throw UsageError(cfg.error());
    if (o.serial.empty()) throw UsageError("--vda5050 needs --serial-number ID");
    vda5050::AdapterConfig v = std::move(cfg).take();
    v.serial = o.serial;
    v.interface_name = o.interface_name;
    require_positive(o.vda_state_period, "--vda-state-period");
    if (!(o.vda_visualization_period >= 0))
      throw UsageError("--vda-visualization-period: must be >= 0");
    v.state_period = o.vda_state_period;
    v.visualization_period = o.vda_visualization_period;
    // Topic levels must not contain MQTT wildcards or separators.
    for (const auto* s : {&v.manufacturer, &v.serial, &v.interface_name})
      if (s->find_first_of("/#+") != std::string::npos)
        throw UsageError("--manufacturer, --serial-number, --interface-name: no '/', '#' or '+'");
    vda = v;
  }
  install_signal_handlers();
  return run_session(
      *scene, std::move(backend), cfg,
      {"serve", {}, o.listen, o.report.empty() ? default_report_dir() : o.report, o.scene_out},
      vda);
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
  add_firmware_option(*app, o->firmware);
  add_no_sonars_option(*app, o->no_sonars);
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
  app->add_option("--tol", o->tol, "goal position tolerance, mm (95 % bound after docking)")
      ->capture_default_str();
  app->add_option("--planner", o->planner, "path planner")
      ->check(CLI::IsMember(planner_names()))
      ->capture_default_str();
  app->add_option("--vda5050", o->vda_url, "mqtt://HOST:PORT: VDA 5050 front end on that broker");
  app->add_option("--manufacturer", o->manufacturer, "VDA 5050 manufacturer (topic level)")
      ->capture_default_str();
  app->add_option("--serial-number", o->serial, "VDA 5050 serial number (topic level)");
  app->add_option("--vda-version", o->vda_version, "VDA 5050 protocol version")
      ->check(CLI::IsMember({"2.1", "3.0"}))
      ->capture_default_str();
  app->add_option("--interface-name", o->interface_name,
                  "first topic level (default uagv for 2.1, vda5050 for 3.0)");
  app->add_option("--map-id", o->map_id, "VDA 5050 mapId of the scene")->capture_default_str();
  app->add_option("--vda-state-period", o->vda_state_period,
                  "s between VDA 5050 states at rest (1 s while driving)")
      ->capture_default_str();
  app->add_option("--vda-visualization-period", o->vda_visualization_period,
                  "s between visualization messages (0: none)")
      ->capture_default_str();
  sim->excludes(tracker)->excludes(serial);
  return {app, [o] { return run_serve(*o); }};
}

}  // namespace mecanum::cli
