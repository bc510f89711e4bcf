#pragma once
// Host-side Mecanum kinematics: value-typed wrapper around the firmware's
// portable template (firmware/core/mecanum_kinematics.h), so host, simulator
// and vehicle share one definition of the geometry.

#include <array>
#include <string>

#include "core/result.hpp"
#include "core/twist2.hpp"
#include "mecanum_kinematics.h"
#include "settings.h"

namespace mecanum {

using mecanum_fw::WheelPosition;

/// Surface speed of each output channel (motor 1..4), mm/s, channel sign applied.
using WheelSpeeds = std::array<double, 4>;

struct MecanumConfig {
  double half_base = 150.0;        ///< la, mm (wheel base 300 mm)
  double half_span = 150.0;        ///< lb, mm (wheel span 300 mm)
  double wheel_diameter = 100.0;   ///< mm
  double wheel_limit = 600.0;      ///< mm/s surface speed (datasheet max. speed 0.6 m/s)
  double counts_per_rev = 3072.0;  ///< encoder counts per wheel revolution ($3)
  /// Geometric wheel driven by channel i.
  std::array<WheelPosition, 4> order{mecanum_fw::kFrontLeft, mecanum_fw::kFrontRight,
                                     mecanum_fw::kRearLeft, mecanum_fw::kRearRight};
  /// +1, or -1 for a channel whose positive command drives its wheel backwards.
  std::array<int, 4> sign{1, 1, 1, 1};

  /// The Nexus kit as wired by the vendor: motors 1..4 = upper-left, lower-left,
  /// lower-right, upper-right, right side mirrored (Omni4WD, DIGEST section 4).
  /// Built from the firmware's factory settings (mecanum_fw::settings_defaults).
  static MecanumConfig nexus_vendor();

  /// Empty when valid, else the reason (positive finite lengths, each wheel once, signs +-1).
  [[nodiscard]] std::string validate() const;
};

/// The host's view of a vehicle whose firmware runs with `s`: geometry, wheel
/// limit, and the wiring (channel order $13, mirrored channels $14) decoded by
/// the firmware's own settings_channels, so host and vehicle cannot disagree.
/// Fails when the settings name a wheel twice (the firmware refuses them too).
Result<MecanumConfig> mecanum_config(const mecanum_fw::Settings& s);

/// Body twist (vehicle frame) -> channel surface speeds. No saturation.
WheelSpeeds inverse_kinematics(const MecanumConfig& cfg, const Twist2& body);

/// Channel surface speeds -> body twist (least squares over the four wheels).
Twist2 forward_kinematics(const MecanumConfig& cfg, const WheelSpeeds& wheels);

/// Factor in [0, 1] that brings every wheel within cfg.wheel_limit (0 for NaN input).
double saturation_scale(const MecanumConfig& cfg, const Twist2& body);

/// The body twist scaled uniformly so that no wheel exceeds its limit; the
/// direction of travel and the turn/translation ratio are kept.
Twist2 saturate(const MecanumConfig& cfg, const Twist2& body);

/// Factor in [0, 1] for the rotation alone that brings every wheel within
/// cfg.wheel_limit with the translation kept (0 when the translation alone
/// needs all of it or more, or for NaN input).
double rotation_headroom_scale(const MecanumConfig& cfg, const Twist2& body);

/// Wheel surface speed (mm/s) -> wheel angular speed (rad/s).
inline double wheel_angular_speed(const MecanumConfig& cfg, double surface_speed) {
  return surface_speed / (0.5 * cfg.wheel_diameter);
}

}  // namespace mecanum
