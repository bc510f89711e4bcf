#pragma once
// Simulated Nexus vehicle: the firmware (its portable core compiled for the
// host, or the real AVR binary in simavr: sim/vehicle_firmware.hpp) drives
// four first-order motors; encoders quantise the wheel rotation; the body
// moves by the wheels' forward kinematics with seeded slip (Mecanum rollers
// lose more sideways); obstacles and the workspace border stop it. The
// firmware's sonar bus master talks to simulated sensors that hear what the
// world's SonarEcho says (sim/sonar_bus_model.hpp).

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <utility>

#include "core/pose2.hpp"
#include "kinematics/mecanum.hpp"
#include "planning/cspace.hpp"
#include "sim/vehicle_firmware.hpp"
#include "vehicle_core.h"

namespace mecanum::sim {

struct VehicleModelConfig {
  MecanumConfig geometry = MecanumConfig::nexus_vendor();
  double motor_tau = 0.05;            ///< s, first-order time constant of a wheel
  double max_wheel_speed = 628.3;     ///< mm/s at PWM 255 (120 rpm at the wheel, 100 mm wheels)
  double counts_per_rev = 3072;       ///< 12 CPR x 4 edges x 64:1
  double slip_sigma = 0.02;           ///< relative random slip of the body motion (seeded)
  double sideways_efficiency = 0.92;  ///< share of the lateral wheel motion that moves the body
  double physics_dt = 0.001;          ///< s
  std::uint64_t seed = 1;
  bool ideal = false;  ///< no slip, no sideways loss
  /// Empty: the host-compiled firmware core; else the AVR firmware ELF run in
  /// simavr (processor in the loop; validate it first with check_avr_elf).
  std::string firmware_elf;
};

class VehicleModel {
 public:
  /// `space` (may be null) detects collisions of the vehicle disc; it must
  /// outlive the model. The firmware starts with its default settings; an
  /// unusable `cfg.firmware_elf` throws std::runtime_error.
  VehicleModel(const VehicleModelConfig& cfg, const ConfigurationSpace* space, const Pose2& start);

  /// A byte arriving at the vehicle's UART.
  void receive(char c);
  /// Bytes the firmware sent since the last call.
  std::string take_output();
  /// Advances by one physics step (the firmware ticks every 10 ms).
  void step();

  [[nodiscard]] double time() const { return static_cast<double>(steps_) * cfg_.physics_dt; }
  [[nodiscard]] const Pose2& pose() const { return pose_; }
  [[nodiscard]] const Twist2& body_twist() const { return twist_; }  ///< vehicle frame, true
  [[nodiscard]] bool collided() const { return !collision_.empty(); }
  [[nodiscard]] const std::string& collision() const { return collision_; }
  /// The host-compiled core (throws std::logic_error with the AVR binary: its
  /// state lives in the AVR's RAM).
  [[nodiscard]] const mecanum_fw::VehicleCore& firmware() const;
  /// The firmware's state where it is visible without the protocol (host core only).
  [[nodiscard]] std::optional<mecanum_fw::State> firmware_state() const {
    return firmware_->state();
  }
  /// Which firmware runs the vehicle (for people).
  [[nodiscard]] std::string firmware_description() const { return firmware_->describe(); }
  [[nodiscard]] const int16_t* pwm() const { return pwm_; }
  /// The wheels stop turning from now on (held or jammed); encoders read no motion.
  void block() { blocked_ = true; }
  /// What each sonar hears (sim/sonar_bus_model.hpp: SonarEcho, called at ping time; a NaN
  /// range = that sensor is broken). Unset: no sensor answers on the bus (all dead).
  void set_sonar_echo(SonarEcho echo) { firmware_->set_sonar_echo(std::move(echo)); }

  /// Obstacles the configuration space does not hold (moving ones, other
  /// vehicles): why the vehicle disc centred at `centre` touches one at time
  /// t, empty when it touches none. Set by the world.
  using ContactCheck = std::function<std::string(Vec2 centre, double t)>;
  void set_contact_check(ContactCheck check) { contact_ = std::move(check); }
  /// Planar speed (mm/s) up to which the vehicle counts as at rest: a moving
  /// obstacle that runs into a vehicle at rest does not stop it (the judging
  /// rule of docs/scene-format.md "Dynamic obstacles"); it is counted.
  static constexpr double kRestSpeed = 20.0;
  /// Contacts with moving obstacles that happened while at rest (physics steps).
  [[nodiscard]] std::uint64_t contact_steps_at_rest() const { return contact_steps_at_rest_; }

 private:
  VehicleModelConfig cfg_;
  const ConfigurationSpace* space_;
  std::unique_ptr<VehicleFirmware> firmware_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> unit_{0.0, 1.0};
  Pose2 pose_;
  Twist2 twist_;
  WheelSpeeds wheel_{};               ///< channel surface speeds, mm/s
  double encoder_[4] = {0, 0, 0, 0};  ///< fractional counts
  int16_t pwm_[4] = {0, 0, 0, 0};
  std::uint64_t steps_ = 0;
  std::string collision_;
  bool blocked_ = false;
  ContactCheck contact_;
  std::uint64_t contact_steps_at_rest_ = 0;
};

}  // namespace mecanum::sim
