#pragma once
// Simulated Nexus vehicle: the firmware's own core (protocol, watchdog, ramps,
// fixed-point wheel PI) drives four first-order motors; encoders quantise the
// wheel rotation; the body moves by the wheels' forward kinematics with
// seeded slip (Mecanum rollers lose more sideways); obstacles and the
// workspace border stop it. The firmware's sonar bus master talks, byte by
// byte and in bus time, to simulated sensors (sim/sonar_bus_model.hpp) that
// hear what the world's SonarEcho says.

#include <cstdint>
#include <random>
#include <string>
#include <utility>

#include "core/pose2.hpp"
#include "kinematics/mecanum.hpp"
#include "planning/cspace.hpp"
#include "sim/sonar_bus_model.hpp"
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
};

class VehicleModel {
 public:
  /// `space` (may be null) detects collisions of the vehicle disc; it must
  /// outlive the model. The firmware starts with its default settings.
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
  [[nodiscard]] const mecanum_fw::VehicleCore& firmware() const { return core_; }
  [[nodiscard]] const int16_t* pwm() const { return pwm_; }
  /// The wheels stop turning from now on (held or jammed); encoders read no motion.
  void block() { blocked_ = true; }
  /// What each sonar hears (sim/sonar_bus_model.hpp: SonarEcho, called at ping time; a NaN
  /// range = that sensor is broken). Unset: no sensor answers on the bus (all dead).
  void set_sonar_echo(SonarEcho echo) { sonar_bus_.set_echo(std::move(echo)); }

 private:
  struct Sink final : mecanum_fw::Sink {
    std::string text;
    void write(const char* s) override { text += s; }
  };
  /// The firmware's sonar port, wired to the simulated bus at the model's time.
  struct SonarWire final : mecanum_fw::SonarPort {
    SonarBusModel* bus = nullptr;
    double t = 0.0;
    bool send(const uint8_t* bytes, uint8_t n) override { return bus->master_send(bytes, n, t); }
    bool read(uint8_t& byte) override { return bus->master_read(byte, t); }
  };

  VehicleModelConfig cfg_;
  const ConfigurationSpace* space_;
  mecanum_fw::VehicleCore core_;
  Sink out_;
  SonarBusModel sonar_bus_;
  SonarWire sonar_wire_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> unit_{0.0, 1.0};
  Pose2 pose_;
  Twist2 twist_;
  WheelSpeeds wheel_{};               ///< channel surface speeds, mm/s
  double encoder_[4] = {0, 0, 0, 0};  ///< fractional counts
  int16_t pwm_[4] = {0, 0, 0, 0};
  std::uint64_t steps_ = 0;
  int steps_per_tick_;
  std::string collision_;
  bool blocked_ = false;
};

}  // namespace mecanum::sim
