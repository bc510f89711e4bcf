// mecanum fleet-sim: N simulated vehicles, each its own vehicle service and
// VDA 5050 adapter (serial numbers sim-001 ...), all on one MQTT broker, so
// a fleet controller can be tested against them. They share one hall: each
// vehicle's simulated world sees the others (collisions, sonar echoes). --bench sends orders to all
// of them and measures order-to-first-acknowledging-state latency and CPU.
#include <fmt/format.h>
#include <sys/resource.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <thread>

#include <nlohmann/json.hpp>

#include "cli_util.hpp"
#include "commands.hpp"
#include "planning/cspace.hpp"
#include "session.hpp"
#include "sim/sim_backend.hpp"
#include "vda5050/adapter.hpp"

namespace mecanum::cli {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

struct FleetCli {
  std::string scene, url, manufacturer = "mecanum", version = "2.1", map_id = "hall";
  int vehicles = 5;
  double speed = 1.0;
  std::uint64_t seed = 1;
  int bench_rounds = 0;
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

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct Vehicle {
  std::string serial;
  Pose2 start;
  std::unique_ptr<service::VehicleService> svc;
  std::unique_ptr<vda5050::VdaAdapter> vda;
};

int bench(const FleetCli& o, const vda5050::AdapterConfig& base, std::vector<Vehicle>& fleet,
          const Scene& scene) {
  const bool v3 = base.version == vda5050::Version::k3_0;
  const auto& w = vda5050::vocabulary(base.version);
  io::MqttOptions mo;
  mo.host = base.host;
  mo.port = base.port;
  mo.client_id = fmt::format("fleet-bench-{}", getpid());
  mo.subscriptions = {fmt::format("{}/{}/{}/+/state", w.interface_name, w.major, o.manufacturer)};
  mo.max_queue = 100000;
  auto c = io::MqttClient::connect(mo);
  if (!c) throw UsageError(c.error());
  auto client = std::move(c).take();
  const ConfigurationSpace space(scene);
  std::vector<double> latencies, drive_lat, stand_lat;
  std::map<std::string, json> last;  // serial -> newest state
  const double cpu0 = cpu_seconds();
  const auto wall0 = Clock::now();
  auto drain = [&](const std::function<bool()>& done, double seconds) {
    const auto end = Clock::now() + std::chrono::duration<double>(seconds);
    while (!done() && Clock::now() < end) {
      auto m = client->next(std::chrono::milliseconds(5));
      if (!m) continue;
      json j = json::parse(m->payload, nullptr, false);
      if (j.is_object() && j.contains("serialNumber")) last[j["serialNumber"]] = j;
    }
    return done();
  };
  for (int r = 0; r < o.bench_rounds; ++r) {
    std::map<std::string, Clock::time_point> sent;
    std::map<std::string, bool> acked;
    for (std::size_t i = 0; i < fleet.size(); ++i) {
      const auto& v = fleet[i];
      const Pose2 here = v.svc->state()->pose;
      // Alternate 0.1 m right and back: short drives, every vehicle busy with states and
      // visualization while the next round's orders arrive.
      // Even rounds drive (the engine plans: in simulation inline, so planning is part of the
      // latency); odd rounds are one node where the vehicle stands (the protocol path alone).
      const bool drive = r % 2 == 0;
      const Vec2 to = v.start.position() + Vec2{(r / 2) % 2 == 0 ? 100.0 : 0.0, 0.0};
      json nodes = json::array(), edges = json::array();
      auto nodepos = [&](Vec2 p) {
        return json{
            {"x", vda5050::m_from_mm(p.x)}, {"y", vda5050::m_from_mm(p.y)}, {"mapId", base.map_id}};
      };
      nodes.push_back({{"nodeId", "a"},
                       {"sequenceId", 0},
                       {"released", true},
                       {"nodePosition", nodepos(here.position())},
                       {"actions", json::array()}});
      if (drive && space.point_free(to)) {
        nodes.push_back({{"nodeId", "b"},
                         {"sequenceId", 2},
                         {"released", true},
                         {"nodePosition", nodepos(to)},
                         {"actions", json::array()}});
        json e{{"edgeId", "ab"}, {"sequenceId", 1}, {"released", true}, {"actions", json::array()}};
        if (!v3) {
          e["startNodeId"] = "a";
          e["endNodeId"] = "b";
        }
        edges.push_back(e);
      }
      const std::string id = fmt::format("bench-{}-{}", r, i);
      json order{{"headerId", r + 1},
                 {"timestamp", "2026-01-01T00:00:00.000Z"},
                 {"version", w.version},
                 {"manufacturer", o.manufacturer},
                 {"serialNumber", v.serial},
                 {"orderId", id},
                 {"orderUpdateId", 0},
                 {"nodes", nodes},
                 {"edges", edges}};
      sent[v.serial] = Clock::now();
      client->publish({v.vda->topic("order"), order.dump(), 0, false});
    }
    // First state naming the order = acknowledged.
    const auto end = Clock::now() + std::chrono::seconds(10);
    while (acked.size() < fleet.size() && Clock::now() < end) {
      auto m = client->next(std::chrono::milliseconds(5));
      if (!m) continue;
      const auto now = Clock::now();
      json j = json::parse(m->payload, nullptr, false);
      if (!j.is_object() || !j.contains("serialNumber")) continue;
      const std::string serial = j["serialNumber"];
      last[serial] = j;
      if (!acked.count(serial) &&
          j["orderId"] == fmt::format("bench-{}-{}", r, std::stoi(serial.substr(4)) - 1)) {
        acked[serial] = true;
        const double ms = std::chrono::duration<double, std::milli>(now - sent[serial]).count();
        latencies.push_back(ms);
        (r % 2 == 0 ? drive_lat : stand_lat).push_back(ms);
      }
    }
    // Wait until every vehicle is idle again (the next order would be refused while active).
    drain(
        [&] {
          // Idle as the fleet sees it: the adapter's own state (its order finished), not only the
          // engine's.
          for (const auto& v : fleet) {
            const auto it = last.find(v.serial);
            if (it == last.end() || !it->second["nodeStates"].empty() ||
                it->second["driving"].get<bool>())
              return false;
            if (v.svc->state()->mode != service::Mode::kIdle) return false;
          }
          return true;
        },
        30);
  }
  const double wall = std::chrono::duration<double>(Clock::now() - wall0).count();
  const double cpu = cpu_seconds() - cpu0;
  for (auto* l : {&latencies, &drive_lat, &stand_lat}) std::sort(l->begin(), l->end());
  auto pct_of = [](const std::vector<double>& l, double p) {
    return l.empty() ? NAN
                     : l[std::min(l.size() - 1,
                                  static_cast<std::size_t>(p * static_cast<double>(l.size())))];
  };
  auto pct = [&](double p) { return pct_of(latencies, p); };
  const std::size_t expected = fleet.size() * static_cast<std::size_t>(o.bench_rounds);
  fmt::print("bench: {} vehicles, {} rounds, {} of {} orders acknowledged\n", fleet.size(),
             o.bench_rounds, latencies.size(), expected);
  fmt::print("  order -> first acknowledging state: p50 {:.1f} ms  p99 {:.1f} ms  max {:.1f} ms\n",
             pct(0.5), pct(0.99), latencies.empty() ? NAN : latencies.back());
  fmt::print("  orders that drive (planning inline in simulation): p50 {:.1f} ms  p99 {:.1f} ms\n",
             pct_of(drive_lat, 0.5), pct_of(drive_lat, 0.99));
  fmt::print("  orders at the standing node (no planning):         p50 {:.1f} ms  p99 {:.1f} ms\n",
             pct_of(stand_lat, 0.5), pct_of(stand_lat, 0.99));
  fmt::print("  CPU of this process: {:.1f} % of a core over {:.1f} s = {:.2f} % per vehicle\n",
             100 * cpu / wall, wall, 100 * cpu / wall / static_cast<double>(fleet.size()));
  return latencies.size() == expected ? 0 : 5;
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
  std::vector<Vehicle> fleet(static_cast<std::size_t>(o.vehicles));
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
    code = bench(o, base, fleet, *scene);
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
  return {app, [o] { return run_fleet(*o); }};
}

}  // namespace mecanum::cli
