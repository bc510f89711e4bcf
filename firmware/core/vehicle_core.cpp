#include "vehicle_core.h"

#include <math.h>
#include <string.h>

namespace mecanum_fw {
namespace {

/// x to the nearest integer, halves away from zero: lroundf without the
/// library's general version (flash); |x| < 2^31 (the callers' ranges).
__attribute__((noinline)) int32_t round_int(float x) {
  return static_cast<int32_t>(x < 0 ? x - 0.5f : x + 0.5f);
}

/// Room a reply needs; the core writes it only when the sink has that much.
bool fits(const Sink& out, uint8_t n) {
  return out.room() >= n;
}

void put_number(Sink& out, float v, uint8_t decimals) {
  char buf[16];
  format_number(buf, v, decimals);
  out.write(buf);
}

/// A report value clamped to +-limit first: its width is then bounded (kStatusMax).
/// Not inlined: its float compares would be repeated at every call.
__attribute__((noinline)) void put_bounded(Sink& out, float v, uint8_t decimals, float limit) {
  put_number(out, v > limit ? limit : v < -limit ? -limit : v, decimals);
}

/// Four values with one decimal, comma-separated.
void put_floats(Sink& out, const float* v, float limit) {
  for (uint8_t i = 0; i < 4; ++i) {
    if (i) out.write(",");
    put_bounded(out, v[i], 1, limit);
  }
}

/// "name" then x, y with one decimal and an angle (or rate) with three.
void put_triple(Sink& out, FStr name, float x, float y, float a, float limit) {
  out.text(name);
  put_bounded(out, x, 1, limit);
  out.write(",");
  put_bounded(out, y, 1, limit);
  out.write(",");
  put_bounded(out, a, 3, limit);
}

void put_ints(Sink& out, const int32_t* v, uint8_t n) {
  char buf[16];
  for (uint8_t i = 0; i < n; ++i) {
    if (i) out.write(",");
    format_fixed(buf, v[i], 0);
    out.write(buf);
  }
}

FStr state_name(State s) {
  switch (s) {
    case State::kIdle:
      return MFW_F("Idle");
    case State::kRun:
      return MFW_F("Run");
    case State::kTimeout:
      return MFW_F("Timeout");
    case State::kAlarm:
      break;
  }
  return MFW_F("Alarm");
}

}  // namespace

void Sink::text(FStr s) {
#ifdef __AVR__
  // Through a small RAM buffer: the sink's write() takes RAM strings.
  const char* p = reinterpret_cast<const char*>(s);
  char buf[17];
  for (;;) {
    uint8_t n = 0;
    while (n < 16 && (buf[n] = static_cast<char>(pgm_read_byte(p))) != 0) ++n, ++p;
    buf[n] = 0;
    if (n) write(buf);
    if (n < 16) return;
  }
#else
  write(reinterpret_cast<const char*>(s));
#endif
}

void VehicleCore::begin(const Settings& s, uint32_t now_ms, bool latched) {
  // All state zero first (one loop instead of a store per member: flash),
  // then what is not: the settings, the state and the clocks.
  static_assert(__is_trivially_copyable(VehicleCore), "begin() zero-fills the core");
  memset(static_cast<void*>(this), 0, sizeof *this);
  settings_ = s;
  apply_settings();  // q_per_mmps_ == 0: starts at rest
  state_ = latched ? State::kAlarm : State::kIdle;
  last_motion_ms_ = last_telemetry_ms_ = last_rx_ms_ = held_since_ms_ = report_since_ms_ = now_ms;
  sonar_.begin(now_ms);
}

void VehicleCore::apply_settings() {
  // Keep the motion across a settings change: re-express it in the new units.
  const BodyTwist target = q_per_mmps_ > 0 ? commanded() : BodyTwist{0, 0, 0};
  const BodyTwist current = q_per_mmps_ > 0 ? ramped() : BodyTwist{0, 0, 0};
  geometry_.half_base = settings_.half_base;
  geometry_.half_span = settings_.half_span;
  geometry_.wheel_limit = settings_.wheel_limit;
  settings_channels(settings_, geometry_.channel_wheel, geometry_.channel_sign);
  const float dt = kTickMs * 0.001f;
  const float mm_per_count = 3.14159265f * settings_.wheel_diameter / settings_.counts_per_rev;
  q_per_mmps_ = dt * 256.0f / mm_per_count;
  mmps_per_count_ = mm_per_count / dt;
  mm_per_4counts_ = 0.25f * mm_per_count;  // the forward kinematics' sums are 4 x
  const int32_t gain_p = round_int(settings_.kp / q_per_mmps_ * 65536.0f);
  const int32_t gain_i = round_int(settings_.ki * dt / q_per_mmps_ * 65536.0f);
  for (uint8_t i = 0; i < 4; ++i) {
    pi_[i].configure(gain_p, gain_i, settings_.max_pwm);
  }
  rad_per_4counts_ = mm_per_4counts_ / (settings_.half_base + settings_.half_span);
  current_ = to_fixed(current.vx, current.vy, current.omega);
  set_target(target.vx, target.vy, target.omega, state_ != State::kRun);
}

VehicleCore::FixedTwist VehicleCore::to_fixed(float vx, float vy, float omega) const {
  const float q = q_per_mmps_;
  return FixedTwist{round_int(vx * q), round_int(vy * q),
                    round_int(omega * (settings_.half_base + settings_.half_span) * q)};
}

BodyTwist VehicleCore::to_body(const FixedTwist& t) const {
  const float l = settings_.half_base + settings_.half_span;
  return BodyTwist{t.vx / q_per_mmps_, t.vy / q_per_mmps_, t.w / (q_per_mmps_ * l)};
}

void VehicleCore::set_target(float vx, float vy, float omega, bool stopping) {
  // Saturate once here (the ramp then moves on a straight line between two
  // feasible twists, and the wheel-speed peak |vx| + |vy| + L|w| is convex, so
  // every ramped twist is feasible too): no division in the control tick.
  const float scale = mecanum_saturation_scale(geometry_, vx, vy, omega);
  target_ = to_fixed(vx * scale, vy * scale, omega * scale);
  // Per-tick step towards it: translation by accel (direction kept), rotation by alpha.
  const float per_tick = kTickMs * 0.001f * q_per_mmps_;  // mm/s^2 -> Q8 counts/tick per tick
  const float lin = (stopping ? settings_.stop_decel : settings_.accel) * per_tick;
  const float rot = (stopping ? settings_.stop_decel
                              : settings_.alpha * (settings_.half_base + settings_.half_span)) *
                    per_tick;
  const float dx = static_cast<float>(target_.vx - current_.vx),
              dy = static_cast<float>(target_.vy - current_.vy);
  const float d = sqrtf(dx * dx + dy * dy);
  const float f = d > lin ? lin / d : 1.0f;
  step_.vx = static_cast<int32_t>(fabsf(dx * f)) + 1;  // + 1: always progress, never stall short
  step_.vy = static_cast<int32_t>(fabsf(dy * f)) + 1;
  step_.w = static_cast<int32_t>(rot) + 1;
}

void VehicleCore::estop() {
  state_ = State::kAlarm;
  held_ = draining_ = false;
  target_ = current_ = step_ = FixedTwist{0, 0, 0};
  for (uint8_t i = 0; i < 4; ++i) pi_[i].reset();
  notes_ |= kNoteAlarm;
}

bool VehicleCore::at_rest() const {
  // One OR of the six words instead of six compares (flash).
  return state_ != State::kRun && !held_ &&
         (current_.vx | current_.vy | current_.w | target_.vx | target_.vy | target_.w) == 0;
}

void VehicleCore::receive(char c, uint32_t now_ms) {
  if (c == '!') {  // E-stop: immediate, latched
    estop();
    return;
  }
  if (c == '?') {
    request_status();
    return;
  }
  last_rx_ms_ = now_ms;
  if (c == '\n') {
    uint8_t reply = dropped_;
    if (reply == 0) {
      Command cmd;
      reply = parse_line(line_, line_len_, cmd);
      if (reply == 0) reply = execute(cmd, now_ms);
    }
    if (reply != kReplyNone) queue_reply(reply);
    line_len_ = 0;
    dropped_ = 0;
    return;
  }
  if (dropped_ != 0) return;  // the rest of a dropped line
  const bool printable = c == '\t' || c == '\r' || (c >= 0x20 && c <= 0x7E);
  if (!printable) {
    dropped_ = kErrBadCharacter;  // radio noise (or an overrun marker): the line must not act
  } else if (line_len_ >= kMaxLine) {
    dropped_ = kErrLineTooLong;
  } else {
    line_[line_len_++] = c;
  }
}

void VehicleCore::queue_reply(uint8_t token) {
  // The HAL stops feeding bytes while the queue is full (accepting()); a host
  // that feeds anyway loses the reply rather than the core overrunning memory.
  if (reply_count_ >= kReplyQueue) return;
  replies_[(reply_first_ + reply_count_) % kReplyQueue] = token;
  ++reply_count_;
}

void VehicleCore::hold_motion(float vx, float vy, float omega, bool stop, uint32_t now_ms) {
  // Acknowledged now, executed once the link pauses: a backlog released at
  // once by a stalled radio only moves the vehicle by its newest line.
  if (held_) {
    ++superseded_;
    // Lines arriving back to back are a backlog, and what runs now is older
    // still: slow down at the stop deceleration until the newest line takes
    // effect (a stalled radio's backlog ending in S then costs the stop
    // ramp, not the burst's duration at the old speed).
    if (!draining_ && state_ == State::kRun) {
      draining_ = true;
      set_target(0, 0, 0, true);
    }
  } else {
    held_since_ms_ = now_ms;
  }
  held_ = true;
  held_stop_ = stop;
  held_twist_ = BodyTwist{vx, vy, omega};
  last_motion_ms_ = now_ms;  // the link is alive
}

void VehicleCore::apply_motion() {
  held_ = draining_ = false;
  state_ = held_stop_ ? State::kIdle : State::kRun;
  set_target(held_twist_.vx, held_twist_.vy, held_twist_.omega, held_stop_);
}

uint8_t VehicleCore::execute(const Command& cmd, uint32_t now_ms) {
  const bool motion = cmd.type == CommandType::kLegacy || cmd.type == CommandType::kVelocity ||
                      cmd.type == CommandType::kStop;
  if (motion && state_ == State::kAlarm) return kErrAlarm;
  switch (cmd.type) {
    case CommandType::kLegacy: {
      // Vendor meaning: rad from the vehicle's right side, pi/2 = ahead (docs/conventions.md).
      // The trigonometry runs here, in the main loop, not in the control tick.
      float vx, vy, omega;
      legacy_body_twist(cmd.a, cmd.b, cmd.c, vx, vy, omega);
      hold_motion(vx, vy, omega, false, now_ms);
      break;
    }
    case CommandType::kVelocity:
      hold_motion(cmd.a, cmd.b, cmd.c, false, now_ms);
      break;
    case CommandType::kStop:
      hold_motion(0, 0, 0, true, now_ms);
      break;
    case CommandType::kStatus:
      request_status();
      return kReplyNone;  // '?' as a line: no ok
    case CommandType::kUnlock:
      if (state_ == State::kAlarm) state_ = State::kIdle;
      break;
    case CommandType::kListSettings:
      return kReplyList;
    case CommandType::kVersion:
      return kReplyVersion;
    case CommandType::kSetSetting:
    case CommandType::kDefaults: {
      Settings trial = settings_;
      if (cmd.type == CommandType::kDefaults) {
        settings_defaults(trial);
      } else {
        if (cmd.setting >= kSettingCount) return kErrUnknownSetting;
        if (!setting_set(trial, cmd.setting, cmd.a)) return kErrSettingRejected;
      }
      // A valid change, but not while moving: a new gain, geometry or ramp
      // would hit a running wheel loop, and the EEPROM write follows.
      if (!at_rest()) return kErrBusy;
      settings_ = trial;
      apply_settings();
      settings_changed_ = true;
      break;
    }
    case CommandType::kNone:
      return kReplyNone;
  }
  return kReplyOk;
}

bool VehicleCore::poll(uint32_t now_ms, Sink& out) {
  if (held_ && (static_cast<uint32_t>(now_ms - last_rx_ms_) >= kQuietMs ||
                static_cast<uint32_t>(now_ms - held_since_ms_) >= kHoldMaxMs))
    apply_motion();
  // Asynchronous messages first, then the replies in line order. An item that
  // does not fit stops the output (the order is kept; nothing is dropped).
  if (notes_ & kNoteAlarm) {
    if (!fits(out, 9)) return true;
    out.text(MFW_F("ALARM:1\r\n"));
    notes_ &= static_cast<uint8_t>(~kNoteAlarm);
  }
  if (notes_ & kNoteTimeout) {
    if (!fits(out, 30)) return true;
    out.text(MFW_F("[MSG:link timeout, stopping]\r\n"));
    notes_ &= static_cast<uint8_t>(~kNoteTimeout);
  }
  if (notes_ & kNoteOverrun) {
    if (!fits(out, 26)) return true;
    out.text(MFW_F("[MSG:receive overrun]\r\n"));
    notes_ &= static_cast<uint8_t>(~kNoteOverrun);
  }
  // A status report waiting for room does not hold up the replies (a '?'
  // every line would starve them); it stays pending, and requests coalesce.
  // But replies back to back (a $$ listing, a burst of lines) would keep the
  // buffer from draining to kStatusMax for ever: once the report has waited
  // kReportWaitMs, the replies wait for it.
  if (notes_ & kNoteStatus) {
    if (fits(out, kStatusMax)) {
      notes_ &= static_cast<uint8_t>(~kNoteStatus);
      report_waiting_ = false;
      report_status(out, now_ms);
      return true;  // one long item per call
    }
    if (!report_waiting_) report_waiting_ = true, report_since_ms_ = now_ms;
    if (static_cast<uint32_t>(now_ms - report_since_ms_) >= kReportWaitMs) return true;
  }
  while (reply_count_ != 0) {
    const uint8_t token = replies_[reply_first_];
    if (token == kReplyList && list_next_ < kSettingCount) {
      // $$ one setting per call: "$9=50000.0000\r\n" (15 bytes) is the longest.
      if (!fits(out, 20)) return true;
      char buf[16];
      out.text(MFW_F("$"));
      format_fixed(buf, list_next_, 0);
      out.write(buf);
      out.text(MFW_F("="));
      put_number(out, setting_get(settings_, list_next_), setting_decimals(list_next_));
      out.text(MFW_F("\r\n"));
      ++list_next_;
      return true;
    }
    if (token == kReplyVersion) {
      if (!fits(out, 30)) return true;
      out.text(MFW_F("[VER:" MECANUM_FW_VERSION "]\r\n"));
    } else if (token != kReplyOk && token != kReplyList) {
      if (!fits(out, 10)) return true;
      out.text(MFW_F("error:"));
      const int32_t code = token;
      put_ints(out, &code, 1);
      out.text(MFW_F("\r\n"));
    }
    if (token == kReplyOk || token >= kReplyList) {
      if (!fits(out, 4)) return true;
      out.text(MFW_F("ok\r\n"));
    }
    list_next_ = 0;
    reply_first_ = static_cast<uint8_t>((reply_first_ + 1) % kReplyQueue);
    --reply_count_;
  }
  return notes_ != 0;
}

namespace {

/// cur moved towards tgt by at most step (step > 0).
int32_t approach(int32_t cur, int32_t tgt, int32_t step) {
  const int32_t rem = tgt - cur;
  if (rem > step) return cur + step;
  if (rem < -step) return cur - step;
  return tgt;
}

}  // namespace

void VehicleCore::tick_rest(uint32_t now_ms) {
  integrate_odometry();
  if (settings_.telemetry_ms > 0 &&
      static_cast<uint32_t>(now_ms - last_telemetry_ms_) >= settings_.telemetry_ms) {
    last_telemetry_ms_ = now_ms;
    request_status();  // coalesces with a report still waiting for room
  }
}

void VehicleCore::control(uint32_t now_ms, const int32_t counts[4], int16_t pwm[4]) {
  // Speed = counts in this tick: a stalled wheel reads 0 (the vendor's
  // last-edge timing kept reporting its old speed).
  for (uint8_t i = 0; i < 4; ++i) {
    counts_[i] = counts[i];
    delta_[i] = have_counts_ ? static_cast<int16_t>(static_cast<uint32_t>(counts[i]) -
                                                    static_cast<uint32_t>(last_counts_[i]))
                             : 0;
    last_counts_[i] = counts[i];
  }
  have_counts_ = true;

  // Command watchdog: a quiet link stops the vehicle until a new motion command.
  if (state_ == State::kRun &&
      static_cast<uint32_t>(now_ms - last_motion_ms_) > settings_.timeout_ms) {
    state_ = State::kTimeout;
    held_ = draining_ = false;  // a line held behind a busy link is as stale as the link
    set_target(0, 0, 0, true);  // the one tick that pays for the float set-up
    notes_ |= kNoteTimeout;
  }
  current_.vx = approach(current_.vx, target_.vx, step_.vx);
  current_.vy = approach(current_.vy, target_.vy, step_.vy);
  current_.w = approach(current_.w, target_.w, step_.w);

  if (state_ == State::kAlarm || (current_.vx | current_.vy | current_.w) == 0) {
    for (uint8_t i = 0; i < 4; ++i) {
      pwm[i] = 0;  // no command: motors off, not held by the PI
      pi_[i].reset();
    }
    return;
  }
  int32_t setpoint[4];
  mecanum_inverse_fixed(geometry_.channel_wheel, geometry_.channel_sign, current_.vx, current_.vy,
                        current_.w, setpoint);
  for (uint8_t i = 0; i < 4; ++i)
    pwm[i] = pi_[i].update(setpoint[i], static_cast<int32_t>(delta_[i]) * 256);
}

void VehicleCore::integrate_odometry() {
  // The forward kinematics (mecanum_forward's rows) on the tick's encoder
  // counts, in integer adds; floats only for the three sums' scaling and the
  // heading (an int8 row sign times a float wheel speed costs a float multiply).
  int32_t sx = 0, sy = 0, sw = 0;
  for (uint8_t i = 0; i < 4; ++i) {
    wheel_speed_[i] = static_cast<float>(delta_[i]) * mmps_per_count_;
    int8_t a, b, c;
    mecanum_row(geometry_.channel_wheel[i], a, b, c);
    const int32_t d = geometry_.channel_sign[i] < 0 ? -delta_[i] : delta_[i];
    sx += d;  // a is +1 for every wheel
    sy += b < 0 ? -d : d;
    sw += c < 0 ? -d : d;
  }
  const float dx = static_cast<float>(sx) * mm_per_4counts_;  // this tick's travel, vehicle frame
  const float dy = static_cast<float>(sy) * mm_per_4counts_;
  const float dphi = static_cast<float>(sw) * rad_per_4counts_;
  // Position with the midpoint heading. sin/cos of the heading itself (~0.2 ms
  // together, after the PWM is written): fewer float operations, and so less
  // flash, than rotating and renormalising a unit vector each tick.
  const float mid = odom_phi_ + 0.5f * dphi, c = cosf(mid), s = sinf(mid);
  odom_x_ += c * dx - s * dy;
  odom_y_ += s * dx + c * dy;
  odom_phi_ += dphi;
  if (odom_phi_ > 3.14159265f) odom_phi_ -= 6.28318531f;
  if (odom_phi_ <= -3.14159265f) odom_phi_ += 6.28318531f;
}

void VehicleCore::report_status(Sink& out, uint32_t now_ms) const {
  // Few calls, each shared (flash is the scarce resource): a field is its
  // name and a comma-separated list.
  out.text(MFW_F("<"));
  out.text(state_name(state_));
  const BodyTwist v = ramped();
  // The ramped twist is saturated (wheel limit <= 5000 mm/s, L >= 2 mm): the
  // clamps never bind; they bound the report's length.
  put_triple(out, MFW_F("|V:"), v.vx, v.vy, v.omega, 9999.9f);
  out.text(MFW_F("|W:"));
  put_floats(out, wheel_speed_, 99999.9f);  // 100 m/s: never a real wheel
  out.text(MFW_F("|C:"));
  put_ints(out, counts_, 4);
  put_triple(out, MFW_F("|O:"), odom_x_, odom_y_, odom_phi_, 3e38f);
  out.text(MFW_F("|R:"));
  const int32_t overruns = rx_overruns_;
  put_ints(out, &overruns, 1);
  int32_t range[kSonarCount], age[kSonarCount];
  for (uint8_t i = 0; i < kSonarCount; ++i) {
    range[i] = sonar_.range_mm(i);
    age[i] = sonar_.age_ms(i, now_ms);
  }
  out.text(MFW_F("|U:"));
  put_ints(out, range, kSonarCount);
  out.text(MFW_F("|UA:"));
  put_ints(out, age, kSonarCount);
  out.text(MFW_F(">\r\n"));
}

}  // namespace mecanum_fw
