#pragma once
// The vehicle's brain, independent of the hardware: bytes in, PWM out.
// The wheel loop runs in fixed point (the ATmega328P has no FPU: four float
// PI loops alone would cost more than the 3000-cycle tick budget); floats are
// used where time does not matter: commands, settings, odometry.
//
//   receive(byte)  -> line assembly, real-time '!' and '?', command parsing;
//                     replies are queued, never written here
//   tick(counts)   -> every kTickMs: speed measurement, command watchdog, ramps
//                     (acceleration limits, no steps into the motors), kinematics,
//                     wheel PI; then odometry and the telemetry request
//   poll(out)      -> between ticks: applies the newest motion line once the link
//                     is quiet, and writes pending replies, each only when the
//                     sink has room for all of it (the UART never makes the core wait)
//
// The AVR main loop feeds it from the UART and the encoder ISRs and writes
// its PWM to the timers; the simulator and the host tests drive the very same
// class. States: Idle (no motion commanded), Run, Timeout (the link went
// quiet; stopped until a new motion command), Alarm (E-stop '!' or a reset
// that was not a power-on; latched until $X; motion commands answer error:6).

#include <stdint.h>

#include "flash_string.h"
#include "mecanum_kinematics.h"
#include "protocol.h"
#include "settings.h"
#include "sonar_bus.h"
#include "wheel_pi.h"

#define MECANUM_FW_VERSION "mecanum-fw 0.3.0"

namespace mecanum_fw {

static const uint16_t kTickMs = 10;  ///< control period (the vendor's 10 ms sample)
static const char kVersion[] = MECANUM_FW_VERSION;
/// A motion line takes effect once no byte has arrived for this long (ms; a
/// byte takes 0.17 ms at 57600 baud): lines arriving back to back are a
/// backlog, and only the newest of them is executed.
static const uint8_t kQuietMs = 2;
/// ... but a motion line is never held longer than this (ms) behind a link
/// that does not pause (0.25 s: a backlog of 0.3 s of 100 Hz lines of up to
/// 48 bytes arrives in less).
static const uint16_t kHoldMaxMs = 250;
/// Largest status report (bytes): the sink must have this much room for it.
/// V and W are clamped (vx, vy to +-9999.9: "-9999.9" 7; omega +-9999.999: 9;
/// wheels +-99999.9: 8), O's x, y print in at most 12 characters (a larger
/// value prints "nan"), phi in 6, a count in 11: "<Timeout" 8 + V 3+25 +
/// W 3+35 + C 3+47 + O 3+32 + R 3+5 + U 3+19 (-1 or 0..9990) + UA 4+23 +
/// ">\r\n" 3 = 219 (the AVR's transmit buffer holds 255).
static const uint8_t kStatusMax = 219;
/// A status report that waited this long for room holds back further replies
/// (ms; a 219-byte report takes 38 ms on the wire at 57600 baud).
static const uint8_t kReportWaitMs = 40;

/// Where replies go (the UART on the AVR, a buffer in tests and the simulator).
class Sink {
 public:
  virtual void write(const char* s) = 0;
  /// Bytes that can be written now without waiting; the core never writes more.
  virtual uint16_t room() const { return 0xFFFF; }
  /// A string in flash (MFW_F("...")).
  void text(FStr s);

 protected:
  ~Sink() = default;
};

enum class State : uint8_t { kIdle, kRun, kTimeout, kAlarm };

struct BodyTwist {
  float vx, vy, omega;  ///< mm/s, mm/s, rad/s in the vehicle frame
};

class VehicleCore {
 public:
  /// Starts with `s` (from EEPROM or defaults), at rest; `latched`: in Alarm
  /// (the AVR passes true after a reset that was not a power-on).
  void begin(const Settings& s, uint32_t now_ms, bool latched = false);
  /// One received byte. '!' and '?' act at once, even inside a line.
  void receive(char c, uint32_t now_ms);
  /// E-stop: motors off, alarm latched, ALARM:1 queued (the real-time '!').
  void estop();
  /// Queues one status report; requests while one is pending coalesce (the real-time '?').
  void request_status() { notes_ |= kNoteStatus; }
  /// One control period. counts: cumulative encoder counts per channel
  /// (wrapping int32 is fine); pwm: signed duty per channel, -255..255.
  void tick(uint32_t now_ms, const int32_t counts[4], int16_t pwm[4]) {
    tick_control(now_ms, counts, pwm);
    tick_rest(now_ms);
  }
  /// tick() in two parts, so the AVR writes the PWM between them: the
  /// time-critical part (speeds, watchdog, ramp, kinematics, PI) ...
  void tick_control(uint32_t now_ms, const int32_t counts[4], int16_t pwm[4]) {
    control(now_ms, counts, pwm);
  }
  /// ... and the rest (float odometry, the telemetry request).
  void tick_rest(uint32_t now_ms);
  /// Applies a held motion line once the link is quiet, then writes pending
  /// output in order, each reply only if out.room() holds all of it, and at
  /// most one long one (a status report or one `$$` line) per call. Returns
  /// true while output is pending (call again; a host sink with unbounded room
  /// empties the queue by calling until false).
  bool poll(uint32_t now_ms, Sink& out);
  /// False while the reply queue is full: the HAL then leaves received bytes
  /// in its buffer (the real-time characters are not affected).
  bool accepting() const { return reply_count_ < kReplyQueue; }
  /// Received bytes are waiting in the HAL's buffer: the link is not quiet,
  /// whenever the core gets to see them.
  void link_busy(uint32_t now_ms) { last_rx_ms_ = now_ms; }
  /// Bytes the receiver dropped since start-up (reported as |R:); an increase
  /// queues [MSG:receive overrun].
  void set_rx_overruns(uint16_t n) {
    if (n != rx_overruns_) notes_ |= kNoteOverrun;
    rx_overruns_ = n;
  }

  State state() const { return state_; }
  /// At rest: not in Run, no motion line held, ramps at zero. Settings change only then.
  bool at_rest() const;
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
  /// Motion lines acknowledged but superseded by a newer one before they took effect.
  uint16_t superseded() const { return superseded_; }
  /// The sonar bus master (the HAL polls it with its port; its ranges go into the report).
  SonarBus& sonar() { return sonar_; }
  const SonarBus& sonar() const { return sonar_; }
  /// Writes the status report <State|V:..|W:..|C:..|O:..|R:..|U:..|UA:..>
  /// (docs/protocol.md); now_ms dates the sonar ranges.
  void report_status(Sink& out, uint32_t now_ms) const;

 private:
  /// A twist in the wheel loop's units: Q8 encoder counts per tick; w is the
  /// rotation's contribution to a wheel, L * omega, in the same unit.
  struct FixedTwist {
    int32_t vx, vy, w;
  };
  enum : uint8_t { kNoteAlarm = 1, kNoteTimeout = 2, kNoteOverrun = 4, kNoteStatus = 8 };
  /// Reply tokens: 0 = ok, 1..kErrBusy = error:N, and multi-line replies.
  enum : uint8_t { kReplyOk = 0, kReplyList = 0x40, kReplyVersion = 0x41, kReplyNone = 0xFF };
  static const uint8_t kReplyQueue = 8;

  /// Executes a parsed line; returns its reply token.
  uint8_t execute(const Command& cmd, uint32_t now_ms);
  void hold_motion(float vx, float vy, float omega, bool stop, uint32_t now_ms);
  void apply_motion();
  void queue_reply(uint8_t token);
  /// Sets the target (saturated) and the per-tick ramp step towards it.
  void set_target(float vx, float vy, float omega, bool stopping);
  void apply_settings();
  /// The time-critical part of tick(): speeds, watchdog, ramp, kinematics, PI.
  void control(uint32_t now_ms, const int32_t counts[4], int16_t pwm[4]);
  /// Odometry from the measured wheels (float, after the control part).
  void integrate_odometry();
  BodyTwist to_body(const FixedTwist& t) const;
  /// mm/s, rad/s -> the wheel loop's units (rounded); the inverse of to_body.
  __attribute__((noinline)) FixedTwist to_fixed(float vx, float vy, float omega) const;

  // No default member initializers: the AVR's static instance is then
  // zero-initialized in .bss instead of by start-up code; begin() sets everything.
  Settings settings_;
  MecanumGeometry<float> geometry_;
  State state_;
  FixedTwist target_, current_, step_;
  // Fixed-point wheel loop (set by apply_settings): mm/s -> Q8 counts/tick,
  // PI gains in Q16 PWM per Q8 count/tick, integrals in Q16 PWM.
  float q_per_mmps_;
  // Odometry scales (set by apply_settings): wheel speed (mm/s) per count in a
  // tick, and a quarter count's travel (mm) and turn (rad): the forward
  // kinematics' sums are 4 x the body motion.
  float mmps_per_count_, mm_per_4counts_, rad_per_4counts_;
  WheelPi pi_[4];
  int16_t delta_[4];
  uint32_t last_motion_ms_, last_telemetry_ms_, last_rx_ms_, held_since_ms_;
  int32_t last_counts_[4], counts_[4];
  bool have_counts_;
  float wheel_speed_[4];  // mm/s, refreshed after each control part
  float odom_x_, odom_y_, odom_phi_;
  // The newest motion line not yet in effect (body twist after the legacy conversion).
  bool held_, held_stop_;
  bool draining_;  ///< a backlog is arriving: ramping down until the newest line takes effect
  BodyTwist held_twist_;
  uint16_t superseded_, rx_overruns_;
  char line_[kMaxLine + 1];
  uint8_t line_len_;
  uint8_t dropped_;  ///< error code of a line being dropped (too long, bad byte), 0 = none
  bool settings_changed_;
  uint8_t notes_;             ///< kNote* bits: pending asynchronous messages
  bool report_waiting_;       ///< a status report is pending without room ...
  uint32_t report_since_ms_;  ///< ... since then
  uint8_t replies_[kReplyQueue], reply_first_, reply_count_, list_next_;
  SonarBus sonar_;
};

}  // namespace mecanum_fw
