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
  apply_settings();
  state_ = State::kIdle;
  target_ = current_ = BodyTwist{0, 0, 0};
  last_motion_ms_ = last_telemetry_ms_ = now_ms;
  have_counts_ = false;
  line_len_ = 0;
  dropped_ = 0;
}

void VehicleCore::apply_settings() {
  geometry_.half_base = settings_.half_base;
  geometry_.half_span = settings_.half_span;
  geometry_.wheel_limit = settings_.wheel_limit;
  settings_channels(settings_, geometry_.channel_wheel, geometry_.channel_sign);
  for (uint8_t i = 0; i < 4; ++i) {
    pi_[i].configure(settings_.kp, settings_.ki, kTickMs * 0.001f, settings_.max_pwm);
    pi_[i].reset();
  }
}

void VehicleCore::receive(char c, uint32_t now_ms, Sink& out) {
  if (c == '!') {  // E-stop: immediate, latched
    state_ = State::kAlarm;
    target_ = current_ = BodyTwist{0, 0, 0};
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
  target_ = BodyTwist{vx, vy, omega};
  last_motion_ms_ = now_ms;
  state_ = State::kRun;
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
      target_ = BodyTwist{0, 0, 0};
      state_ = State::kIdle;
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

void VehicleCore::tick(uint32_t now_ms, const int32_t counts[4], int16_t pwm[4], Sink& out) {
  const float dt = kTickMs * 0.001f;
  const float mm_per_count = 3.14159265f * settings_.wheel_diameter / settings_.counts_per_rev;
  for (uint8_t i = 0; i < 4; ++i) {
    counts_[i] = counts[i];
    const int32_t delta = have_counts_
                              ? static_cast<int32_t>(static_cast<uint32_t>(counts[i]) -
                                                     static_cast<uint32_t>(last_counts_[i]))
                              : 0;
    wheel_speed_[i] = static_cast<float>(delta) * mm_per_count / dt;  // a stalled wheel reads 0
    last_counts_[i] = counts[i];
  }
  have_counts_ = true;

  // Command watchdog: a quiet link stops the vehicle until a new motion command.
  if (state_ == State::kRun && elapsed(now_ms, last_motion_ms_, settings_.timeout_ms)) {
    state_ = State::kTimeout;
    target_ = BodyTwist{0, 0, 0};
    out.line("[MSG:link timeout, stopping]");
  }
  const bool stopping = state_ == State::kTimeout || state_ == State::kIdle;
  const float l = settings_.half_base + settings_.half_span;
  const float accel = stopping ? settings_.stop_decel : settings_.accel;
  const float alpha = stopping ? settings_.stop_decel / l : settings_.alpha;
  current_ = ramp_towards(current_, target_, accel, alpha, dt);

  const bool at_rest = current_.vx == 0 && current_.vy == 0 && current_.omega == 0;
  if (state_ == State::kAlarm || at_rest) {
    for (uint8_t i = 0; i < 4; ++i) {
      pwm[i] = 0;  // no command: motors off, not held by the PI
      pi_[i].reset();
    }
  } else {
    const float scale =
        mecanum_saturation_scale(geometry_, current_.vx, current_.vy, current_.omega);
    float setpoint[4];
    mecanum_inverse(geometry_, current_.vx * scale, current_.vy * scale, current_.omega * scale,
                    setpoint);
    for (uint8_t i = 0; i < 4; ++i)
      pwm[i] = static_cast<int16_t>(lroundf(pi_[i].update(setpoint[i], wheel_speed_[i])));
  }

  // Odometry from the measured wheels (least squares), midpoint heading.
  float vx, vy, w;
  mecanum_forward(geometry_, wheel_speed_, vx, vy, w);
  const float mid = odom_phi_ + 0.5f * w * dt;
  odom_x_ += (cosf(mid) * vx - sinf(mid) * vy) * dt;
  odom_y_ += (sinf(mid) * vx + cosf(mid) * vy) * dt;
  odom_phi_ += w * dt;
  if (odom_phi_ > 3.14159265f) odom_phi_ -= 6.28318531f;
  if (odom_phi_ <= -3.14159265f) odom_phi_ += 6.28318531f;

  if (settings_.telemetry_ms > 0 &&
      elapsed(now_ms, last_telemetry_ms_, settings_.telemetry_ms - 1)) {
    last_telemetry_ms_ = now_ms;
    report_status(out);
  }
}

void VehicleCore::report_status(Sink& out) const {
  out.write("<");
  out.write(state_name(state_));
  out.write("|V:");
  write_number(out, current_.vx, 1), out.write(","), write_number(out, current_.vy, 1),
      out.write(",");
  write_number(out, current_.omega, 3);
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
