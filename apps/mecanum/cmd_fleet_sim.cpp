// mecanum fleet-sim: N simulated vehicles, each its own vehicle service and
// VDA 5050 adapter (serial numbers sim-001 ...), all on one MQTT broker, so
// a fleet controller can be tested against them. They share one hall: each
// vehicle's simulated world sees the others (collisions, sonar echoes). --bench sends orders to all
// of them and measures order-to-first-acknowledging-state latency and CPU.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <thread>

#include "cli_util.hpp"
#include "commands.hpp"
#include "fleet_bench.hpp"
#include "planning/cspace.hpp"
#include "session.hpp"
#include "sim/sim_backend.hpp"
#include "vda5050/adapter.hpp"

namespace mecanum::cli {
namespace {

struct FleetCli {
  std::string scene, url, manufacturer = "mecanum", version = "2.1", map_id = "hall";
  int vehicles = 5;
  double speed = 1.0;
  std::uint64_t seed = 1;
  int bench_rounds = 0;
  std::string bench_log;
};

/// Free start poses on a grid over the workspace, far enough apart for the vehicles to pass.
std::vector<Pose2> start_poses(const Scene& scene, int n) {
  const ConfigurationSpace space(scene);
  const double step = 2 * scene.vehicle_radius + 2 * scene.safety_margin + 100;
  std::vector<Pose2> out;
  const auto& w = scene.workspace;
  for (double y = w.ymin + step / 2; y < w.ymax && static_cast<int>(out.size()) < n; y += step)
    for (double x = w.xmin + step / 2; x < w.xmax && static_cast<int>(out.size()) < n; x += step)
      if (space.point_free({x, y}) &&  // and not inside what stands there when the run starts
          dynamic_obstacle_distance(scene.dynamic_obstacles, {x, y}, 0.0) > space.inflation())
        out.push_back({x, y, 0.0});
  return out;
}

int run_fleet(const FleetCli& o) {
  const auto scene = load_scene(o.scene);
  if (!scene) throw UsageError(scene.error());
  if (o.vehicles < 1 || o.vehicles > 200) throw UsageError("--vehicles: must be in 1..200");
  if (!(o.speed > 0 && o.speed <= 100)) throw UsageError("--speed: must be in (0, 100]");
  const auto cfg = vda5050::adapter_config(o.url, o.version, o.manufacturer, o.map_id);
  if (!cfg) throw UsageError(cfg.error());
  const auto poses = start_poses(*scene, o.vehicles);
  if (static_cast<int>(poses.size()) < o.vehicles)
    throw UsageError(
        fmt::format("--vehicles: the scene has free room for {} vehicles", poses.size()));
  const vda5050::AdapterConfig base = *cfg;
  install_signal_handlers();
  std::vector<FleetVehicle> fleet(static_cast<std::size_t>(o.vehicles));
  std::vector<std::string> serials;
  for (int i = 0; i < o.vehicles; ++i) serials.push_back(fmt::format("sim-{:03d}", i + 1));
  // One hall: every vehicle's world sees the others as moving discs (collisions, sonar echoes).
  const auto hall = std::make_shared<sim::SharedHall>(serials, scene->vehicle_radius);
  std::atomic<bool> abort{false};
  for (int i = 0; i < o.vehicles; ++i) {
    auto& v = fleet[static_cast<std::size_t>(i)];
    v.serial = serials[static_cast<std::size_t>(i)];
    v.start = poses[static_cast<std::size_t>(i)];
    Scene s = *scene;
    s.start = v.start;
    sim::WorldConfig w;
    w.seed = o.seed + static_cast<std::uint64_t>(i);
    w.hall = hall;
    w.hall_slot = static_cast<std::size_t>(i);
    service::ServiceConfig cfg;
    cfg.engine.planner.seed = w.seed;
    v.svc = std::make_unique<service::VehicleService>(
        s, std::make_unique<sim::SimBackend>(s, w, o.speed), cfg);
    if (auto r = v.svc->start(abort); !r) throw UsageError(v.serial + ": " + r.error());
    vda5050::AdapterConfig c = base;
    c.serial = v.serial;
    v.vda = std::make_unique<vda5050::VdaAdapter>(*v.svc, c);
    if (auto r = v.vda->start(); !r) throw UsageError(v.serial + ": " + r.error());
  }
  fmt::print(
      "mecanum fleet-sim: {} vehicles on {} ({}), topics {}\n", o.vehicles, o.url, o.version,
      fleet.front().vda->topic("").substr(
          0, fleet.front().vda->topic("").rfind('/', fleet.front().vda->topic("").size() - 2)) +
          "/+/...");
  std::fflush(stdout);
  int code = 0;
  if (o.bench_rounds > 0) {
    FleetBenchOptions b;
    b.rounds = o.bench_rounds;
    b.manufacturer = o.manufacturer;
    b.log_path = o.bench_log;
    code = run_fleet_bench(b, base, fleet, *scene);
  } else {
    while (signal_exit_code() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    code = signal_exit_code();
  }
  for (auto& v : fleet) v.vda->stop();
  for (auto& v : fleet) v.svc->shutdown();
  return code;
}

}  // namespace

Command add_fleet_sim(CLI::App& parent) {
  auto o = std::make_shared<FleetCli>();
  auto* app = parent.add_subcommand(
      "fleet-sim",
      "N simulated vehicles, each a vehicle service with VDA 5050, on one MQTT broker");
  app->add_option("--scene", o->scene, "scene file")->required();
  app->add_option("--vehicles", o->vehicles, "number of vehicles")->capture_default_str();
  app->add_option("--vda5050", o->url, "mqtt://HOST:PORT of the broker")->required();
  app->add_option("--speed", o->speed, "simulated seconds per wall-clock second")
      ->capture_default_str();
  app->add_option("--manufacturer", o->manufacturer, "VDA 5050 manufacturer")
      ->capture_default_str();
  app->add_option("--vda-version", o->version, "VDA 5050 version")
      ->check(CLI::IsMember({"2.1", "3.0"}))
      ->capture_default_str();
  app->add_option("--map-id", o->map_id, "mapId")->capture_default_str();
  app->add_option("--seed", o->seed, "random seed of the first vehicle")->capture_default_str();
  app->add_option(
      "--bench", o->bench_rounds,
      "rounds of orders to every vehicle; prints latency percentiles and CPU, then exits");
  app->add_option("--bench-log", o->bench_log,
                  "with --bench: one JSON line per order (its answer, latency, reason)");
  return {app, [o] { return run_fleet(*o); }};
}

}  // namespace mecanum::cli
