#pragma once
// The whole simulated lab in one process, stepped in simulated time: vehicle
// (firmware core + physics), tracker and the two directions of the radio
// link. No sockets, no sleeping; bit-for-bit repeatable for a seed. The
// real-time server (mecanum sim-world) wraps the same models.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "planning/cspace.hpp"
#include "planning/scene.hpp"
#include "sim/link_model.hpp"
#include "sim/shared_hall.hpp"
#include "sim/sonar_model.hpp"
#include "sim/tracker_model.hpp"
#include "sim/vehicle_model.hpp"

namespace mecanum::sim {

struct WorldConfig {
  std::uint64_t seed = 1;
  bool ideal = false;  ///< no noise, no latency, no slip: every model ideal
  VehicleModelConfig vehicle;
  TrackerNoise tracker;
  LinkConfig link;
  MarkerMount mount;
  SonarNoise sonar;
  /// Other vehicles in the same hall (fleet-sim): this world publishes its
  /// vehicle's true pose into `hall_slot` and sees the others as discs.
  std::shared_ptr<SharedHall> hall;
  std::size_t hall_slot = 0;
  /// The configuration with every effect off (--ideal).
  static WorldConfig ideal_world(std::uint64_t seed = 1);
};

class LockstepWorld {
 public:
  /// The vehicle stands at the scene's start; collisions are checked against
  /// the obstacles inflated by the vehicle radius (the safety margin is the
  /// planner's business, not physics).
  LockstepWorld(const Scene& scene, const WorldConfig& cfg);
  // The vehicle's hooks point back here: the world stays where it was built.
  LockstepWorld(const LockstepWorld&) = delete;
  LockstepWorld& operator=(const LockstepWorld&) = delete;

  /// Bytes the host writes to the vehicle's serial port now.
  void host_write(const std::string& bytes);
  /// Bytes that have arrived at the host by now.
  std::string host_read();
  /// Advances simulated time by `seconds` (whole physics steps).
  void advance(double seconds);

  [[nodiscard]] double now() const { return vehicle_.time(); }
  [[nodiscard]] const VehicleModel& vehicle() const { return vehicle_; }
  [[nodiscard]] std::optional<TrackerSample> tracker() const { return tracker_.latest(now()); }
  [[nodiscard]] const Scene& scene() const { return scene_; }
  /// What the sonar with bus address `address` hears when it pings at t (the
  /// true vehicle pose now, obstacles at t): range in mm or nullopt (no echo);
  /// NaN when no sensor answers (none with that address in the scene, or it
  /// is past its `fail_at`). The vehicle's sonar bus calls this (SonarEcho).
  std::optional<double> sonar_echo(std::uint8_t address, double t);
  /// The other vehicles of the hall as this world last saw them (refreshed every 10 ms).
  [[nodiscard]] const std::vector<VehicleDisc>& other_vehicles() const { return others_; }
  // Fault injection (tests, what-if runs):
  /// Changes the host -> vehicle direction of the link (e.g. loss = 1: silence).
  void set_link(const LinkConfig& uplink) { to_vehicle_.set_config(uplink); }
  /// Changes the vehicle -> host direction (e.g. corruption: the host hears garbage).
  void set_downlink(const LinkConfig& downlink) { to_host_.set_config(downlink); }
  /// The camera no longer sees the vehicle (every frame a dropout).
  void set_tracker_blind(bool blind) { tracker_.set_dropout(blind ? 1.0 : default_dropout_); }
  /// The tracker answers slower from now on (rate, latency).
  void set_tracker_timing(double rate_hz, double latency_s) {
    tracker_.set_timing(rate_hz, latency_s);
  }
  /// Probability of spurious reflections from now on.
  void set_tracker_outliers(double p) { tracker_.set_outlier(p); }
  /// A consistent reflection: every tracker sample captured in [t_from, t_to)
  /// is shifted by `offset` (world frame, mm).
  void set_tracker_offset(double t_from, double t_to, const Vec2& offset) {
    tracker_.set_offset(t_from, t_to, offset);
  }
  /// The wheels stop turning (the vehicle is held or jammed).
  void block_vehicle() { vehicle_.block(); }

 private:
  /// Why the vehicle disc at `centre` touches a dynamic obstacle present at t
  /// or another vehicle; empty when it touches none.
  [[nodiscard]] std::string contact(Vec2 centre, double t) const;
  void share_with_hall();

  Scene scene_;
  ConfigurationSpace space_;
  VehicleModel vehicle_;
  TrackerModel tracker_;
  LinkModel to_vehicle_, to_host_;
  SonarModel sonar_;
  std::shared_ptr<SharedHall> hall_;
  std::size_t hall_slot_;
  std::vector<VehicleDisc> others_;
  std::vector<BoundingCircle> dynamic_bounds_;  ///< of each dynamic obstacle's shape
  std::uint64_t hall_steps_ = 0;
  std::string host_inbox_;
  double default_dropout_;
};

}  // namespace mecanum::sim
