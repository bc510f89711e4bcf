#pragma once
// The vehicle's brain, independent of the hardware: bytes in, PWM out.
// The wheel loop runs in fixed point (the ATmega328P has no FPU: four float
// PI loops alone would cost more than the 3000-cycle tick budget); floats are
// used where time does not matter: commands, settings, odometry, reports.
//
//   receive(byte)  -> line assembly, real-time '!' and '?', command execution, replies
//   tick(counts)   -> every kTickMs: speed measurement, command watchdog, ramps
//                     (acceleration limits, no steps into the motors), kinematics,
//                     wheel PI; then odometry and telemetry
//
// The AVR main loop feeds it from the UART and the encoder ISRs and writes
// its PWM to the timers; the simulator and the host tests drive the very same
// class. States: Idle (no motion commanded), Run, Timeout (the link went
// quiet; stopped until a new motion command), Alarm (E-stop '!', latched
// until $X; motion commands answer error:6).

#include <stdint.h>

#include "mecanum_kinematics.h"
#include "protocol.h"
#include "settings.h"
#include "wheel_pi.h"

namespace mecanum_fw {

static const uint16_t kTickMs = 10;  ///< control period (the vendor's 10 ms sample)
static const char kVersion[] = "mecanum-fw 0.1.0";

/// Where replies go (the UART on the AVR, a buffer in tests and the simulator).
class Sink {
 public:
  virtual void write(const char* s) = 0;
  void line(const char* s) {
    write(s);
    write("\r\n");
  }

 protected:
  ~Sink() = default;
};

enum class State : uint8_t { kIdle, kRun, kTimeout, kAlarm };

struct BodyTwist {
  float vx, vy, omega;  ///< mm/s, mm/s, rad/s in the vehicle frame
};

class VehicleCore {
 public:
  /// Starts with `s` (from EEPROM or defaults), at rest.
  void begin(const Settings& s, uint32_t now_ms);
  /// One received byte. '!' and '?' act at once, even inside a line.
  void receive(char c, uint32_t now_ms, Sink& out);
  /// One control period. counts: cumulative encoder counts per channel
  /// (wrapping int32 is fine); pwm: signed duty per channel, -255..255.
  void tick(uint32_t now_ms, const int32_t counts[4], int16_t pwm[4], Sink& out);

  State state() const { return state_; }
  const Settings& settings() const { return settings_; }
  /// True once after a setting changed (the HAL then writes the EEPROM).
  bool take_settings_changed() {
    const bool c = settings_changed_;
    settings_changed_ = false;
    return c;
  }
  /// Commanded twist after saturation, and the ramped twist the wheels follow (mm/s, rad/s).
  BodyTwist commanded() const { return to_body(target_); }
  BodyTwist ramped() const { return to_body(current_); }
  /// Measured wheel surface speeds, mm/s per channel (a stalled wheel reads 0).
  const float* wheel_speed() const { return wheel_speed_; }
  float odom_x() const { return odom_x_; }
  float odom_y() const { return odom_y_; }
  float odom_phi() const { return odom_phi_; }
  /// Writes the status report <State|V:..|W:..|C:..|O:..> (docs/protocol.md).
  void report_status(Sink& out) const;

 private:
  /// A twist in the wheel loop's units: Q8 encoder counts per tick; w is the
  /// rotation's contribution to a wheel, L * omega, in the same unit.
  struct FixedTwist {
    int32_t vx, vy, w;
  };

  void execute(const Command& cmd, uint32_t now_ms, Sink& out);
  void set_motion(float vx, float vy, float omega, uint32_t now_ms);
  /// Sets the target (saturated) and the per-tick ramp step towards it.
  void set_target(float vx, float vy, float omega, bool stopping);
  void apply_settings();
  /// The time-critical part of tick(): speeds, watchdog, ramp, kinematics, PI.
  void control(uint32_t now_ms, const int32_t counts[4], int16_t pwm[4], Sink& out);
  /// Odometry from the measured wheels (float, after the control part).
  void integrate_odometry();
  BodyTwist to_body(const FixedTwist& t) const;

  Settings settings_;
  MecanumGeometry<float> geometry_;
  State state_ = State::kIdle;
  FixedTwist target_{0, 0, 0}, current_{0, 0, 0}, step_{0, 0, 0};
  // Fixed-point wheel loop (set by apply_settings): mm/s -> Q8 counts/tick,
  // PI gains in Q16 PWM per Q8 count/tick, integrals in Q16 PWM.
  float q_per_mmps_ = 0;
  WheelPi pi_[4];
  int16_t delta_[4] = {0, 0, 0, 0};
  float cos_phi_ = 1, sin_phi_ = 0;
  uint32_t last_motion_ms_ = 0, last_telemetry_ms_ = 0;
  int32_t last_counts_[4] = {0, 0, 0, 0}, counts_[4] = {0, 0, 0, 0};
  bool have_counts_ = false;
  float wheel_speed_[4] = {0, 0, 0, 0};  // mm/s, refreshed after each control part
  float odom_x_ = 0, odom_y_ = 0, odom_phi_ = 0;
  char line_[kMaxLine + 1];
  uint8_t line_len_ = 0;
  uint8_t dropped_ = 0;  ///< error code of a line being dropped (too long, bad byte), 0 = none
  bool settings_changed_ = false;
};

}  // namespace mecanum_fw
