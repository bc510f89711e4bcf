#pragma once
// The simulated lab as a VehicleBackend: the lockstep world (vehicle with the
// firmware core, tracker, radio link) on a simulated clock that runs at
// `speed` times the wall clock. The service sees only what the lab would
// give it: tracker answers when they arrive, bytes on the serial line.

#include <chrono>
#include <mutex>

#include "service/vehicle_backend.hpp"
#include "sim/lockstep_world.hpp"

namespace mecanum::sim {

class SimBackend final : public service::VehicleBackend {
 public:
  /// speed: simulated seconds per wall second (> 0); the world starts at the scene's start pose.
  SimBackend(const Scene& scene, const WorldConfig& cfg, double speed);

  [[nodiscard]] double now() const override;
  bool wait_until(double t, const std::atomic<bool>& stop) override;
  std::optional<service::TrackerReading> tracker() override;
  void send(const std::string& bytes) override;
  std::string receive() override;
  [[nodiscard]] bool link_connected() const override { return true; }
  [[nodiscard]] std::optional<Pose2> truth() const override;
  [[nodiscard]] std::string describe() const override;
  [[nodiscard]] bool simulated_clock() const override { return true; }

  /// Fault injection for tests and what-if runs, called between ticks from the
  /// service's loop thread (see VehicleService::set_tick_hook). Never used by the service.
  LockstepWorld& world() { return world_; }

 private:
  LockstepWorld world_;
  double speed_;
  std::uint64_t seed_;
  bool ideal_;
  std::chrono::steady_clock::time_point wall_start_;
  double last_capture_ = -1;
};

}  // namespace mecanum::sim
