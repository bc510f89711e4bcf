#pragma once
// A vehicle service on the simulated lab for tests: the real engine, the real
// firmware core behind the simulated radio link, driven as fast as the CPU
// allows (the simulated clock does not wait for the wall clock). The tick hook
// records the true vehicle state every tick and injects faults; tests read
// the truth from here, the service never does.

#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "service/vehicle_service.hpp"
#include "sim/sim_backend.hpp"

namespace mecanum::testing {

/// A scene file of the source tree (path relative to it), loaded or the test fails.
inline Scene load_source_scene(const std::string& relative) {
  auto s = load_scene(std::string(MECANUM_SOURCE_DIR) + "/" + relative);
  EXPECT_TRUE(s) << s.error();
  return s ? *s : Scene{};
}

/// A shipped scene (scenes/NAME.yaml).
inline Scene load_test_scene(const std::string& name) {
  return load_source_scene("scenes/" + name + ".yaml");
}

struct TruthSample {
  double t;
  Pose2 pose;
  Twist2 twist;  ///< vehicle frame, true
  /// The firmware's own state (nullopt with the AVR binary: it lives in its RAM).
  std::optional<mecanum_fw::State> firmware;
};

class ServiceRig {
 public:
  using Fault = std::function<void(double t, sim::LockstepWorld&)>;

  explicit ServiceRig(const Scene& scene, std::uint64_t seed = 1, bool ideal = false,
                      double speed = 1e9, service::ServiceConfig cfg = {},
                      const std::function<void(sim::WorldConfig&)>& world = {}) {
    sim::WorldConfig w = ideal ? sim::WorldConfig::ideal_world(seed) : sim::WorldConfig{};
    w.seed = seed;
    if (world) world(w);
    auto backend = std::make_unique<sim::SimBackend>(scene, w, speed);
    sim_ = backend.get();
    cfg.engine.planner.seed = seed;
    svc_ = std::make_unique<service::VehicleService>(scene, std::move(backend), cfg);
    svc_->set_tick_hook([this](double t) {
      std::lock_guard lock(mutex_);
      if (fault_) fault_(t, sim_->world());
      const auto& v = sim_->world().vehicle();
      truth_.push_back({t, v.pose(), v.body_twist(), v.firmware_state()});
    });
  }
  ~ServiceRig() { svc_->shutdown(); }

  void start() {
    std::atomic<bool> never{false};
    auto r = svc_->start(never);
    ASSERT_TRUE(r) << r.error();
  }
  /// Replaces the fault injection (called on the loop thread every tick).
  void set_fault(Fault f) {
    std::lock_guard lock(mutex_);
    fault_ = std::move(f);
  }
  service::VehicleService& svc() { return *svc_; }
  std::shared_ptr<const service::ServiceState> state() const { return svc_->state(); }

  /// Polls until pred(state) holds or `service_seconds` of service time pass
  /// (and a wall-clock guard); returns whether it held.
  bool wait_for(const std::function<bool(const service::ServiceState&)>& pred,
                double service_seconds) {
    const double t_end = state()->t + service_seconds;
    const auto wall_end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    for (;;) {
      const auto s = state();
      if (pred(*s)) return true;
      if (s->t > t_end || std::chrono::steady_clock::now() > wall_end) return false;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }
  /// Waits for mission `id` to end; returns its final info.
  service::MissionInfo wait_mission(std::uint64_t id, double service_seconds = 120) {
    service::MissionInfo out;
    wait_for(
        [&](const service::ServiceState& s) {
          if (s.mission && s.mission->id == id && s.mission->ended()) {
            out = *s.mission;
            return true;
          }
          return false;
        },
        service_seconds);
    return out;
  }
  std::vector<TruthSample> truth() const {
    std::lock_guard lock(mutex_);
    return truth_;
  }
  TruthSample last_truth() const {
    std::lock_guard lock(mutex_);
    return truth_.empty() ? TruthSample{} : truth_.back();
  }

 private:
  sim::SimBackend* sim_ = nullptr;
  std::unique_ptr<service::VehicleService> svc_;
  mutable std::mutex mutex_;
  Fault fault_;
  std::vector<TruthSample> truth_;
};

}  // namespace mecanum::testing
