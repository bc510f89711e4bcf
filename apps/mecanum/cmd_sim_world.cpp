// mecanum sim-world: the whole simulated lab as one process, behind the
// hardware's interfaces (2dTracker HTTP API, firmware protocol on a pty).
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <memory>
#include <thread>

#include "cli_util.hpp"
#include "commands.hpp"
#include "sim/sim_world_server.hpp"

namespace mecanum::cli {
namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) {
  g_stop = 1;
}

struct SimWorldCli {
  std::string scene, link, firmware;
  int port = 1201;
  std::uint64_t seed = 1;
  bool ideal = false;
  double duration = 0;  ///< s, 0 = until Ctrl-C / SIGTERM
};

int run_sim_world(const SimWorldCli& o) {
  const auto scene = load_scene(o.scene);
  if (!scene) throw UsageError(scene.error());
  if (o.port < 0 || o.port > 65535)
    throw UsageError(fmt::format("--port {} is not a TCP port", o.port));
  require_positive(o.duration, "--duration", true);
  require_firmware(o.firmware);
  sim::SimWorldOptions opt;
  opt.port = o.port;
  opt.link = o.link;
  opt.world = o.ideal ? sim::WorldConfig::ideal_world(o.seed) : sim::WorldConfig{};
  opt.world.seed = o.seed;
  opt.world.vehicle.firmware_elf = o.firmware;
  auto server = sim::SimWorldServer::start(*scene, opt);
  if (!server) {
    std::fprintf(stderr, "mecanum sim-world: %s\n", server.error().c_str());
    return 1;
  }
  const auto& s = *server;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  fmt::print("sim-world: scene '{}', vehicle at ({:.0f}, {:.0f}, {:.3f}), seed {}{}\n", scene->name,
             scene->start.x, scene->start.y, scene->start.phi, o.seed, o.ideal ? ", ideal" : "");
  if (!o.firmware.empty()) fmt::print("firmware: {} in simavr (real time)\n", o.firmware);
  fmt::print("tracker: http://127.0.0.1:{}/index.html\n", s->port());
  fmt::print("serial: {}{}\n", s->serial_path(),
             o.link.empty() ? "" : " (linked at " + o.link + ")");
  std::fflush(stdout);
  const auto t0 = std::chrono::steady_clock::now();
  bool reported = false;
  double behind_reported = 0;  // falling behind real time is said while it happens
  while (!g_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (const double behind = s->dropped_time(); behind >= behind_reported + 0.5) {
      fmt::print(stderr, "sim-world: warning: {:.1f} s behind real time so far (CPU too slow)\n",
                 behind);
      behind_reported = behind;
    }
    if (!reported && !s->collision().empty()) {
      fmt::print("sim-world: {} (the vehicle stays there)\n", s->collision());
      std::fflush(stdout);
      reported = true;
    }
    if (o.duration > 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > o.duration)
      break;
  }
  s->stop();
  const Pose2 p = s->true_pose();
  fmt::print("sim-world: stopped after {:.1f} s, vehicle at ({:.1f}, {:.1f}, {:.3f})\n",
             s->sim_time(), p.x, p.y, p.phi);
  if (s->dropped_time() > 0)
    fmt::print("sim-world: the simulation ran {:.1f} s behind real time (too slow a CPU for it)\n",
               s->dropped_time());
  return 0;
}

}  // namespace

Command add_sim_world(CLI::App& parent) {
  auto o = std::make_shared<SimWorldCli>();
  auto* app = parent.add_subcommand(
      "sim-world", "Run the simulated lab: tracker HTTP API and vehicle serial port");
  app->add_option("--scene", o->scene, "scene file; the vehicle starts at its start pose")
      ->required();
  app->add_option("--port", o->port, "HTTP port on 127.0.0.1 (0 = any free port)")
      ->capture_default_str();
  app->add_option("--link", o->link, "also create a symlink to the vehicle's pty at PATH");
  app->add_option("--seed", o->seed, "random seed of noise, slip and link")->capture_default_str();
  app->add_flag("--ideal", o->ideal, "no noise, latency, dropouts, outliers or slip");
  app->add_option("--duration", o->duration, "stop after S seconds (default: until Ctrl-C)");
  add_firmware_option(*app, o->firmware);
  return {app, [o] { return run_sim_world(*o); }};
}

}  // namespace mecanum::cli
