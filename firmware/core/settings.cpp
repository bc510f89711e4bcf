#include "settings.h"

namespace mecanum_fw {
namespace {

float* field(Settings& s, uint8_t id) {
  float* const f[kSettingCount] = {
      &s.kp,         &s.ki,           &s.wheel_diameter, &s.counts_per_rev, &s.wheel_limit,
      &s.half_base,  &s.half_span,    &s.accel,          &s.alpha,          &s.stop_decel,
      &s.timeout_ms, &s.telemetry_ms, &s.max_pwm,        &s.channel_order,  &s.channel_signs};
  return id < kSettingCount ? f[id] : 0;
}

}  // namespace

SettingInfo setting_info(uint8_t id) {
  // A switch, not a table: on the AVR a const table would sit in scarce RAM.
  switch (id) {
    case 0:
      return {0.0f, 10.0f};  // kp
    case 1:
      return {0.0f, 1000.0f};  // ki
    case 2:
      return {10.0f, 1000.0f};  // wheel diameter
    case 3:
      return {1.0f, 100000.0f};  // counts per revolution
    case 4:
      return {1.0f, 5000.0f};  // wheel limit
    case 5:
    case 6:
      return {1.0f, 2000.0f};  // half base, half span
    case 7:
      return {1.0f, 20000.0f};  // accel
    case 8:
      return {0.01f, 100.0f};  // alpha
    case 9:
      return {10.0f, 50000.0f};  // stop decel
    case 10:
      return {50.0f, 10000.0f};  // timeout
    case 11:
      return {0.0f, 10000.0f};  // telemetry period
    case 12:
      return {0.0f, 255.0f};  // max pwm
    case 13:
      return {0.0f, 3333.0f};  // channel order
    case 14:
      return {0.0f, 15.0f};  // channel signs
    default:
      return {0.0f, 0.0f};
  }
}

void settings_defaults(Settings& s) {
  s.kp = 0.1363f;
  s.ki = 6.82f;
  s.wheel_diameter = 100.0f;
  s.counts_per_rev = 3072.0f;
  s.wheel_limit = 600.0f;
  s.half_base = 150.0f;
  s.half_span = 150.0f;
  s.accel = 800.0f;
  s.alpha = 8.0f;
  s.stop_decel = 2500.0f;  // 600 mm/s to rest in 0.24 s: inside the 300 ms the watchdog promises
  s.timeout_ms = 500.0f;
  s.telemetry_ms = 0.0f;
  s.max_pwm = 255.0f;
  s.channel_order = 231.0f;  // 0,2,3,1: motors 1..4 = FL, RL, RR, FR (vendor wiring)
  s.channel_signs = 12.0f;   // channels 3 and 4 (the right side) mirrored
}

float setting_get(const Settings& s, uint8_t id) {
  float* f = field(const_cast<Settings&>(s), id);
  return f ? *f : 0.0f;
}

bool settings_channels(const Settings& s, uint8_t wheel[4], int8_t sign[4]) {
  const long order = static_cast<long>(s.channel_order + 0.5f);
  const long mask = static_cast<long>(s.channel_signs + 0.5f);
  uint8_t seen = 0;
  long div = 1000;
  for (uint8_t i = 0; i < 4; ++i, div /= 10) {
    const long digit = (order / div) % 10;
    if (digit > 3) return false;
    wheel[i] = static_cast<uint8_t>(digit);
    seen |= static_cast<uint8_t>(1u << digit);
    sign[i] = (mask >> i) & 1 ? -1 : 1;
  }
  return seen == 0x0F;
}

bool setting_set(Settings& s, uint8_t id, float value) {
  float* f = field(s, id);
  const SettingInfo info = setting_info(id);
  if (!f || !(value >= info.min && value <= info.max)) return false;
  Settings trial = s;
  *field(trial, id) = value;
  uint8_t wheel[4];
  int8_t sign[4];
  if (!settings_channels(trial, wheel, sign)) return false;
  s = trial;
  return true;
}

uint16_t crc16(const uint8_t* data, uint16_t n) {
  uint16_t crc = 0xFFFF;
  for (uint16_t i = 0; i < n; ++i) {
    crc ^= static_cast<uint16_t>(data[i]) << 8;
    for (uint8_t b = 0; b < 8; ++b)
      crc = crc & 0x8000 ? static_cast<uint16_t>((crc << 1) ^ 0x1021)
                         : static_cast<uint16_t>(crc << 1);
  }
  return crc;
}

}  // namespace mecanum_fw
