#pragma once
// Firmware settings: what `$$` lists and `$N=value` changes, stored in EEPROM
// with a version and a CRC (defaults when either does not match).
//
// Speed control units: the vendor's PI (PID_Beta6, Kc 0.35, reset time 0.02 s,
// 10 ms sample) acts on motor-shaft rpm scaled 0..8000 -> 0..1 and outputs
// 0..1 -> PWM 0..255. One mm/s of wheel surface speed is 60 / (pi * 100 mm) * 64
// = 12.22 motor rpm, so in PWM per mm/s:
//   kp = 0.35 * 255 * 12.22 / 8000 = 0.1363,   ki = kp / 0.02 s = 6.82 per mm.
//
// Settings are typed: counts, periods, a PWM limit, a wheel order and a bit
// mask are integers (a float mask would have to be rounded at every use, and
// integer compares in the control tick are cheap on the AVR).

#include <stdint.h>

namespace mecanum_fw {

/// 2: typed record (version 1 held 15 floats; it fails the check and loads the defaults).
static const uint16_t kSettingsVersion = 2;

struct Settings {
  float kp;                 ///< $0  PWM per mm/s
  float ki;                 ///< $1  PWM per mm (per mm/s and s)
  float wheel_diameter;     ///< $2  mm
  float wheel_limit;        ///< $4  mm/s, largest wheel surface speed commanded
  float half_base;          ///< $5  mm (la)
  float half_span;          ///< $6  mm (lb)
  float accel;              ///< $7  mm/s^2, ramp of the commanded translation
  float alpha;              ///< $8  rad/s^2, ramp of the commanded rotation
  float stop_decel;         ///< $9  mm/s^2, deceleration of watchdog stops
  uint32_t counts_per_rev;  ///< $3  encoder counts per wheel revolution (12 CPR x 4 edges x 64)
  uint16_t timeout_ms;      ///< $10 ms without a motion command before the vehicle stops
  uint16_t telemetry_ms;    ///< $11 ms between telemetry reports, 0 = off
  uint16_t channel_order;   ///< $13 wheel per channel, 4 digits (0 FL 1 FR 2 RL 3 RR): 231 = 0231
  uint8_t max_pwm;          ///< $12 PWM limit 0..255
  uint8_t channel_signs;    ///< $14 mirrored channels as a bit mask (bit i = channel i reversed)
};

static const uint8_t kSettingCount = 15;

struct SettingInfo {
  float min, max;
};

/// Valid range of setting i (inclusive).
SettingInfo setting_info(uint8_t id);

/// Decimals `$$` prints for setting i: 4 for the real-valued ones, 0 for integers.
uint8_t setting_decimals(uint8_t id);

/// Factory defaults: the Nexus kit as wired by the vendor.
void settings_defaults(Settings& s);

/// Value of setting i.
float setting_get(const Settings& s, uint8_t id);

/// Sets setting i if `value` lies in its range (and is whole for an integer
/// setting) and the result stays consistent; returns false (and leaves s
/// unchanged) otherwise.
bool setting_set(Settings& s, uint8_t id, float value);

/// Channel i's wheel and sign, decoded from channel_order / channel_signs.
/// Returns false if the order does not name each wheel exactly once.
bool settings_channels(const Settings& s, uint8_t wheel[4], int8_t sign[4]);

/// CRC-16/CCITT-FALSE over n bytes; `crc` continues an earlier CRC.
uint16_t crc16(const uint8_t* data, uint16_t n, uint16_t crc = 0xFFFF);

}  // namespace mecanum_fw
