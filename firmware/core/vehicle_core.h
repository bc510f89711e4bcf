#pragma once
// The vehicle's brain, independent of the hardware: bytes in, PWM out.
//
//   receive(byte)  -> line assembly, real-time '!' and '?', command execution, replies
//   tick(counts)   -> every kTickMs: speed measurement, command watchdog, ramps,
//                     kinematics with saturation, wheel PI, odometry, telemetry
//
// The AVR main loop feeds it from the UART and the encoder ISRs and writes
// its PWM to the timers; the simulator and the host tests drive the very same
// class. States: Idle (no motion commanded), Run, Timeout (the link went
// quiet; stopped until a new motion command), Alarm (E-stop '!', latched
// until $X; motion commands answer error:6).

#include <stdint.h>

#include "mecanum_kinematics.h"
#include "protocol.h"
#include "ramp.h"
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
  const BodyTwist& commanded() const { return target_; }
  const BodyTwist& ramped() const { return current_; }
  const float* wheel_speed() const { return wheel_speed_; }  ///< measured, mm/s per channel
  float odom_x() const { return odom_x_; }
  float odom_y() const { return odom_y_; }
  float odom_phi() const { return odom_phi_; }
  /// Writes the status report <State|V:..|W:..|C:..|O:..> (docs/protocol.md).
  void report_status(Sink& out) const;

 private:
  void execute(const Command& cmd, uint32_t now_ms, Sink& out);
  void set_motion(float vx, float vy, float omega, uint32_t now_ms);
  void apply_settings();

  Settings settings_;
  MecanumGeometry<float> geometry_;
  WheelPi pi_[4];
  State state_ = State::kIdle;
  BodyTwist target_{0, 0, 0}, current_{0, 0, 0};
  uint32_t last_motion_ms_ = 0, last_telemetry_ms_ = 0;
  int32_t last_counts_[4] = {0, 0, 0, 0}, counts_[4] = {0, 0, 0, 0};
  bool have_counts_ = false;
  float wheel_speed_[4] = {0, 0, 0, 0};
  float odom_x_ = 0, odom_y_ = 0, odom_phi_ = 0;
  char line_[kMaxLine + 1];
  uint8_t line_len_ = 0;
  uint8_t dropped_ = 0;  ///< error code of a line being dropped (too long, bad byte), 0 = none
  bool settings_changed_ = false;
};

}  // namespace mecanum_fw
