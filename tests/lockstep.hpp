#pragma once
// The mission engine driven in lockstep with the simulated lab on one thread
// (no service loop, no timing): deterministic per seed. Shared by the engine's
// tests (test_engine, test_engine_safety).

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <functional>
#include <vector>

#include "service/engine.hpp"
#include "sim/sim_backend.hpp"

namespace mecanum::testing {

struct Lockstep {
  sim::SimBackend sim;
  service::MissionEngine engine;
  std::vector<service::TickRecord> log;
  explicit Lockstep(const Scene& scene, std::uint64_t seed,
                    const service::EngineConfig& cfg = service::EngineConfig{})
      : sim(
            scene,
            [&] {
              sim::WorldConfig w;
              w.seed = seed;
              return w;
            }(),
            1e9),
        engine(scene, cfg, /*inline_planning=*/true) {}

  std::vector<Pose2> truth;                  ///< the true pose at every tick, for the tests
  std::vector<double> truth_t, truth_speed;  ///< its time (s) and true speed (mm/s)
  /// Runs ticks for `seconds` of simulated time; `edit` may change the input.
  void run(double seconds, const std::function<void(service::TickInput&)>& edit = {}) {
    const std::atomic<bool> never{false};
    const double end = sim.now() + seconds;
    while (sim.now() < end) {
      sim.wait_until(sim.now() + 0.01, never);
      service::TickInput in;
      in.t = sim.now();
      in.tracker = sim.tracker();
      in.link_bytes = sim.receive();
      if (edit) edit(in);
      sim.send(engine.tick(in));
      log.push_back(engine.last_record());
      truth.push_back(sim.world().vehicle().pose());
      truth_t.push_back(in.t);
      const Twist2 v = sim.world().vehicle().body_twist();
      truth_speed.push_back(std::hypot(v.vx, v.vy));
    }
  }
  void start() {
    for (int i = 0; i < 300 && !engine.ready(); ++i) run(0.01);
    ASSERT_TRUE(engine.ready()) << engine.startup_status(sim.now());
  }
};

}  // namespace mecanum::testing
