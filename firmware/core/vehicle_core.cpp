#include "vehicle_core.h"

#include <math.h>

namespace mecanum_fw {
namespace {

void write_number(Sink& out, float v, uint8_t decimals) {
  char buf[16];
  format_number(buf, v, decimals);
  out.write(buf);
}

void write_error(Sink& out, uint8_t code) {
  char buf[16];
  out.write("error:");
  format_number(buf, code, 0);
  out.line(buf);
}

const char* state_name(State s) {
  switch (s) {
    case State::kIdle:
      return "Idle";
    case State::kRun:
      return "Run";
    case State::kTimeout:
      return "Timeout";
    case State::kAlarm:
      return "Alarm";
  }
  return "?";
}

bool elapsed(uint32_t now, uint32_t since, float ms) {
  return static_cast<float>(static_cast<uint32_t>(now - since)) > ms;  // wrap-safe
}

}  // namespace

void VehicleCore::begin(const Settings& s, uint32_t now_ms) {
  settings_ = s;
  target_ = current_ = step_ = FixedTwist{0, 0, 0};
  apply_settings();
  state_ = State::kIdle;
  last_motion_ms_ = last_telemetry_ms_ = now_ms;
  have_counts_ = false;
  line_len_ = 0;
  dropped_ = 0;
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
  q_per_mmps_ = settings_.counts_per_rev / (3.14159265f * settings_.wheel_diameter) * dt * 256.0f;
  const int32_t gain_p = static_cast<int32_t>(lroundf(settings_.kp / q_per_mmps_ * 65536.0f));
  const int32_t gain_i = static_cast<int32_t>(lroundf(settings_.ki * dt / q_per_mmps_ * 65536.0f));
  for (uint8_t i = 0; i < 4; ++i) {
    pi_[i].configure(gain_p, gain_i, static_cast<int16_t>(settings_.max_pwm));
    pi_[i].reset();
  }
  const float l = settings_.half_base + settings_.half_span;
  current_ = FixedTwist{static_cast<int32_t>(lroundf(current.vx * q_per_mmps_)),
                        static_cast<int32_t>(lroundf(current.vy * q_per_mmps_)),
                        static_cast<int32_t>(lroundf(current.omega * l * q_per_mmps_))};
  set_target(target.vx, target.vy, target.omega, state_ != State::kRun);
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
  const float l = settings_.half_base + settings_.half_span, q = q_per_mmps_;
  target_ = FixedTwist{static_cast<int32_t>(lroundf(vx * scale * q)),
                       static_cast<int32_t>(lroundf(vy * scale * q)),
                       static_cast<int32_t>(lroundf(omega * scale * l * q))};
  // Per-tick step towards it: translation by accel (direction kept), rotation by alpha.
  const float dt = kTickMs * 0.001f;
  const float lin = (stopping ? settings_.stop_decel : settings_.accel) * dt * q;
  const float rot = (stopping ? settings_.stop_decel : settings_.alpha * l) * dt * q;
  const float dx = static_cast<float>(target_.vx - current_.vx),
              dy = static_cast<float>(target_.vy - current_.vy);
  const float d = sqrtf(dx * dx + dy * dy);
  const float f = d > lin ? lin / d : 1.0f;
  step_.vx = static_cast<int32_t>(fabsf(dx * f)) + 1;  // + 1: always progress, never stall short
  step_.vy = static_cast<int32_t>(fabsf(dy * f)) + 1;
  step_.w = static_cast<int32_t>(rot) + 1;
}

void VehicleCore::receive(char c, uint32_t now_ms, Sink& out) {
  if (c == '!') {  // E-stop: immediate, latched
    state_ = State::kAlarm;
    target_ = current_ = step_ = FixedTwist{0, 0, 0};
    for (uint8_t i = 0; i < 4; ++i) pi_[i].reset();
    out.line("ALARM:1");
    return;
  }
  if (c == '?') {
    report_status(out);
    return;
  }
  if (c == '\n') {
    if (dropped_ != 0) {
      write_error(out, dropped_);
    } else {
      Command cmd;
      const uint8_t err = parse_line(line_, line_len_, cmd);
      if (err)
        write_error(out, err);
      else if (cmd.type != CommandType::kNone)
        execute(cmd, now_ms, out);
    }
    line_len_ = 0;
    dropped_ = 0;
    return;
  }
  if (dropped_ != 0) return;  // the rest of a dropped line
  const bool printable = c == '\t' || c == '\r' || (c >= 0x20 && c <= 0x7E);
  if (!printable) {
    dropped_ = kErrBadCharacter;  // radio noise: the line must not act
  } else if (line_len_ >= kMaxLine) {
    dropped_ = kErrLineTooLong;
  } else {
    line_[line_len_++] = c;
  }
}

void VehicleCore::set_motion(float vx, float vy, float omega, uint32_t now_ms) {
  last_motion_ms_ = now_ms;
  state_ = State::kRun;
  set_target(vx, vy, omega, false);
}

void VehicleCore::execute(const Command& cmd, uint32_t now_ms, Sink& out) {
  const bool motion = cmd.type == CommandType::kLegacy || cmd.type == CommandType::kVelocity ||
                      cmd.type == CommandType::kStop;
  if (motion && state_ == State::kAlarm) {
    write_error(out, kErrAlarm);
    return;
  }
  switch (cmd.type) {
    case CommandType::kLegacy: {
      // Vendor meaning: rad from the vehicle's right side, pi/2 = ahead (docs/conventions.md).
      const float speed = cmd.a;
      set_motion(speed * sinf(cmd.b), -speed * cosf(cmd.b), cmd.c, now_ms);
      break;
    }
    case CommandType::kVelocity:
      set_motion(cmd.a, cmd.b, cmd.c, now_ms);
      break;
    case CommandType::kStop:
      state_ = State::kIdle;
      set_target(0, 0, 0, true);
      break;
    case CommandType::kStatus:
      report_status(out);
      return;  // '?' as a line: no ok
    case CommandType::kUnlock:
      if (state_ == State::kAlarm) state_ = State::kIdle;
      break;
    case CommandType::kListSettings:
      for (uint8_t i = 0; i < kSettingCount; ++i) {
        out.write("$");
        write_number(out, i, 0);
        out.write("=");
        write_number(out, setting_get(settings_, i), 4);
        out.write("\r\n");
      }
      break;
    case CommandType::kSetSetting:
      if (cmd.setting >= kSettingCount) return write_error(out, kErrUnknownSetting);
      if (!setting_set(settings_, cmd.setting, cmd.a)) return write_error(out, kErrSettingRejected);
      apply_settings();
      settings_changed_ = true;
      break;
    case CommandType::kVersion:
      out.write("[VER:");
      out.write(kVersion);
      out.line("]");
      break;
    case CommandType::kDefaults:
      settings_defaults(settings_);
      apply_settings();
      settings_changed_ = true;
      break;
    case CommandType::kNone:
      return;
  }
  out.line("ok");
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

void VehicleCore::tick(uint32_t now_ms, const int32_t counts[4], int16_t pwm[4], Sink& out) {
  control(now_ms, counts, pwm, out);
  integrate_odometry();
  if (settings_.telemetry_ms > 0 &&
      elapsed(now_ms, last_telemetry_ms_, settings_.telemetry_ms - 1)) {
    last_telemetry_ms_ = now_ms;
    report_status(out);
  }
}

void VehicleCore::control(uint32_t now_ms, const int32_t counts[4], int16_t pwm[4], Sink& out) {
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
  if (state_ == State::kRun && elapsed(now_ms, last_motion_ms_, settings_.timeout_ms)) {
    state_ = State::kTimeout;
    set_target(0, 0, 0, true);  // the one tick that pays for the float set-up
    out.line("[MSG:link timeout, stopping]");
  }
  current_.vx = approach(current_.vx, target_.vx, step_.vx);
  current_.vy = approach(current_.vy, target_.vy, step_.vy);
  current_.w = approach(current_.w, target_.w, step_.w);

  if (state_ == State::kAlarm || (current_.vx == 0 && current_.vy == 0 && current_.w == 0)) {
    for (uint8_t i = 0; i < 4; ++i) {
      pwm[i] = 0;  // no command: motors off, not held by the PI
      pi_[i].reset();
    }
    return;
  }
  // Inverse kinematics with adds only (the row signs are fixed per channel;
  // an int32 multiply by +-1 would cost ~40 cycles each on the AVR).
  const int32_t plus = current_.vx + current_.vy, minus = current_.vx - current_.vy;
  for (uint8_t i = 0; i < 4; ++i) {
    const uint8_t wheel = geometry_.channel_wheel[i];
    const bool cross = wheel == kFrontLeft || wheel == kRearRight;  // vx - vy
    const bool left = wheel == kFrontLeft || wheel == kRearLeft;    // - L w
    int32_t sp = (cross ? minus : plus) + (left ? -current_.w : current_.w);
    if (geometry_.channel_sign[i] < 0) sp = -sp;
    pwm[i] = pi_[i].update(sp, static_cast<int32_t>(delta_[i]) * 256);
  }
}

void VehicleCore::integrate_odometry() {
  const float dt = kTickMs * 0.001f;
  const float mm_per_count = 3.14159265f * settings_.wheel_diameter / settings_.counts_per_rev;
  for (uint8_t i = 0; i < 4; ++i)
    wheel_speed_[i] = static_cast<float>(delta_[i]) * mm_per_count / dt;
  float vx, vy, w;
  mecanum_forward(geometry_, wheel_speed_, vx, vy, w);
  // Heading as a unit vector, rotated by a small angle each tick (no sin/cos
  // per tick), renormalised to stop drift; position with the midpoint heading.
  const float dphi = w * dt;
  const float c_new = cos_phi_ - sin_phi_ * dphi, s_new = sin_phi_ + cos_phi_ * dphi;
  const float norm = 1.5f - 0.5f * (c_new * c_new + s_new * s_new);
  const float cm = 0.5f * (cos_phi_ + c_new * norm), sm = 0.5f * (sin_phi_ + s_new * norm);
  odom_x_ += (cm * vx - sm * vy) * dt;
  odom_y_ += (sm * vx + cm * vy) * dt;
  cos_phi_ = c_new * norm;
  sin_phi_ = s_new * norm;
  odom_phi_ += dphi;
  if (odom_phi_ > 3.14159265f) odom_phi_ -= 6.28318531f;
  if (odom_phi_ <= -3.14159265f) odom_phi_ += 6.28318531f;
}

void VehicleCore::report_status(Sink& out) const {
  out.write("<");
  out.write(state_name(state_));
  const BodyTwist v = ramped();
  out.write("|V:");
  write_number(out, v.vx, 1), out.write(","), write_number(out, v.vy, 1), out.write(",");
  write_number(out, v.omega, 3);
  out.write("|W:");
  for (uint8_t i = 0; i < 4; ++i) {
    if (i) out.write(",");
    write_number(out, wheel_speed_[i], 1);
  }
  out.write("|C:");
  for (uint8_t i = 0; i < 4; ++i) {
    if (i) out.write(",");
    write_number(out, static_cast<float>(counts_[i]), 0);
  }
  out.write("|O:");
  write_number(out, odom_x_, 1), out.write(","), write_number(out, odom_y_, 1), out.write(",");
  write_number(out, odom_phi_, 3);
  out.line(">");
}

}  // namespace mecanum_fw
