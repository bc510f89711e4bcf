#include "settings.h"

#include <stddef.h>

#include "flash_string.h"

namespace mecanum_fw {
namespace {

enum Type : uint8_t { kReal, kU32, kU16, kU8 };

struct Desc {
  uint8_t offset;  ///< of the field in Settings
  uint8_t type;
  float min, max;
};

// One table in flash instead of a switch per property (range, type, field).
const Desc kDesc[kSettingCount] MFW_FLASH = {
    {offsetof(Settings, kp), kReal, 0.0f, 10.0f},
    {offsetof(Settings, ki), kReal, 0.0f, 1000.0f},
    {offsetof(Settings, wheel_diameter), kReal, 10.0f, 1000.0f},
    {offsetof(Settings, counts_per_rev), kU32, 1.0f, 100000.0f},
    {offsetof(Settings, wheel_limit), kReal, 1.0f, 5000.0f},
    {offsetof(Settings, half_base), kReal, 1.0f, 2000.0f},
    {offsetof(Settings, half_span), kReal, 1.0f, 2000.0f},
    {offsetof(Settings, accel), kReal, 1.0f, 20000.0f},
    {offsetof(Settings, alpha), kReal, 0.01f, 100.0f},
    {offsetof(Settings, stop_decel), kReal, 10.0f, 50000.0f},
    {offsetof(Settings, timeout_ms), kU16, 50.0f, 10000.0f},
    {offsetof(Settings, telemetry_ms), kU16, 0.0f, 10000.0f},
    {offsetof(Settings, max_pwm), kU8, 0.0f, 255.0f},
    {offsetof(Settings, channel_order), kU16, 0.0f, 3333.0f},
    {offsetof(Settings, channel_signs), kU8, 0.0f, 15.0f},
};

Desc desc(uint8_t id) {
  Desc d;
  flash_copy(&d, &kDesc[id], sizeof d);
  return d;
}

}  // namespace

SettingInfo setting_info(uint8_t id) {
  if (id >= kSettingCount) return {0.0f, 0.0f};
  const Desc d = desc(id);
  return {d.min, d.max};
}

uint8_t setting_decimals(uint8_t id) {
  return id < kSettingCount && desc(id).type == kReal ? 4 : 0;
}

namespace {

// A record in flash copied at once (flash: ~130 bytes less than a store per field).
const Settings kDefaults MFW_FLASH = {
    0.1363f,  // kp
    6.82f,    // ki
    100.0f,   // wheel_diameter
    600.0f,   // wheel_limit
    150.0f,   // half_base
    150.0f,   // half_span
    800.0f,   // accel
    8.0f,     // alpha
    2500.0f,  // stop_decel: 600 mm/s to rest in 0.24 s, inside the 300 ms the watchdog promises
    3072,     // counts_per_rev
    500,      // timeout_ms
    0,        // telemetry_ms
    231,      // channel_order: 0,2,3,1: motors 1..4 = FL, RL, RR, FR (vendor wiring)
    255,      // max_pwm
    12,       // channel_signs: channels 3 and 4 (the right side) mirrored
};

}  // namespace

void settings_defaults(Settings& s) {
  flash_copy(&s, &kDefaults, sizeof s);
}

float setting_get(const Settings& s, uint8_t id) {
  if (id >= kSettingCount) return 0.0f;
  const Desc d = desc(id);
  const uint8_t* p = reinterpret_cast<const uint8_t*>(&s) + d.offset;
  switch (d.type) {
    case kReal:
      return *reinterpret_cast<const float*>(p);
    case kU32:
      return static_cast<float>(*reinterpret_cast<const uint32_t*>(p));
    case kU16:
      return static_cast<float>(*reinterpret_cast<const uint16_t*>(p));
    default:
      return static_cast<float>(*p);
  }
}

bool settings_channels(const Settings& s, uint8_t wheel[4], int8_t sign[4]) {
  uint16_t order = s.channel_order;
  uint8_t seen = 0;
  for (uint8_t i = 4; i-- > 0;) {  // last digit = channel 4
    const uint8_t digit = static_cast<uint8_t>(order % 10);
    order = static_cast<uint16_t>(order / 10);
    if (digit > 3) return false;
    wheel[i] = digit;
    seen |= static_cast<uint8_t>(1u << digit);
    sign[i] = (s.channel_signs >> i) & 1 ? -1 : 1;
  }
  return seen == 0x0F && order == 0;
}

bool setting_set(Settings& s, uint8_t id, float value) {
  if (id >= kSettingCount) return false;
  const Desc d = desc(id);
  if (!(value >= d.min && value <= d.max)) return false;
  Settings trial = s;
  uint8_t* p = reinterpret_cast<uint8_t*>(&trial) + d.offset;
  const uint32_t whole = static_cast<uint32_t>(value);  // value >= 0 for every integer setting
  if (d.type != kReal && static_cast<float>(whole) != value) return false;  // "$14=3.5"
  switch (d.type) {
    case kReal:
      *reinterpret_cast<float*>(p) = value;
      break;
    case kU32:
      *reinterpret_cast<uint32_t*>(p) = whole;
      break;
    case kU16:
      *reinterpret_cast<uint16_t*>(p) = static_cast<uint16_t>(whole);
      break;
    default:
      *p = static_cast<uint8_t>(whole);
  }
  uint8_t wheel[4];
  int8_t sign[4];
  if (!settings_channels(trial, wheel, sign)) return false;
  s = trial;
  return true;
}

uint16_t crc16(const uint8_t* data, uint16_t n, uint16_t crc) {
  for (uint16_t i = 0; i < n; ++i) {
    crc ^= static_cast<uint16_t>(data[i]) << 8;
    for (uint8_t b = 0; b < 8; ++b)
      crc = crc & 0x8000 ? static_cast<uint16_t>((crc << 1) ^ 0x1021)
                         : static_cast<uint16_t>(crc << 1);
  }
  return crc;
}

}  // namespace mecanum_fw
