// mecanum fleet-sim: N simulated vehicles, each its own vehicle service and
// VDA 5050 adapter (serial numbers sim-001 ...), all on one MQTT broker, so
// a fleet controller can be tested against them. They share one hall: each
// vehicle's simulated world sees the others (collisions, sonar echoes). --bench sends orders to all
// of them and judges every answer (fleet_bench.cpp).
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
  double bench_idle_timeout = 10.0;
};

/// Free start poses on a grid, `step` apart, row by row: centred in the workspace, or from its
/// corner (half a step in).
std::vector<Pose2> grid_poses(const Scene& scene, const ConfigurationSpace& space, double step,
                              bool centred) {
  std::vector<Pose2> out;
  const auto& w = scene.workspace;
  const double nx = std::floor((w.xmax - w.xmin) / step), ny = std::floor((w.ymax - w.ymin) / step);
  const double x0 = centred ? w.xmin + (w.xmax - w.xmin - (nx - 1) * step) / 2 : w.xmin + step / 2;
  const double y0 = centred ? w.ymin + (w.ymax - w.ymin - (ny - 1) * step) / 2 : w.ymin + step / 2;
  for (double j = 0; j < ny; ++j)
    for (double i = 0; i < nx; ++i) {
      const Vec2 p{x0 + i * step, y0 + j * step};
      if (space.point_free(p) &&  // and not inside what stands there when the run starts
          dynamic_obstacle_distance(scene.dynamic_obstacles, p, 0.0) > space.inflation())
        out.push_back({p.x, p.y, 0.0});
    }
  return out;
}

/// Start poses for n vehicles, as far apart as the hall allows (up to the sonars' range): the
/// farther apart, the less a vehicle's sonars take its neighbours for obstacles in its way
/// (at the closest spacing, a gap of 100 mm plus two safety margins, they block each other's
/// every move). Fewer than n when the hall has no room for them at the closest spacing.
std::vector<Pose2> start_poses(const Scene& scene, int n) {
  const ConfigurationSpace space(scene);
  const double closest = 2 * scene.vehicle_radius + 2 * scene.safety_margin + 100;
  std::vector<double> steps;
  for (double step = 3000; step > closest; step -= 50) steps.push_back(step);
  steps.push_back(closest);
  std::vector<Pose2> poses;
  for (const double step : steps) {
    for (const bool centred : {true, false}) {
      poses = grid_poses(scene, space, step, centred);
      if (static_cast<int>(poses.size()) >= n) {
        poses.resize(static_cast<std::size_t>(n));
        return poses;
      }
    }
  }
  return poses;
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
    b.idle_timeout_s = o.bench_idle_timeout;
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
  app->add_option("--bench-idle-timeout", o->bench_idle_timeout,
                  "with --bench: s a vehicle may take for a round's order before the bench "
                  "cancels it (cancelOrder)")
      ->check(CLI::Range(0.5, 120.0))
      ->capture_default_str();
  return {app, [o] { return run_fleet(*o); }};
}

}  // namespace mecanum::cli
