#pragma once
// The one place where the thesis' and the vendor's conventions meet ours.
//
// Legacy line (DIGEST section 3): "SPEED:RAD:OMEGA\n", e.g. "200:1.5708:0.0000".
//   SPEED  integer mm/s, 0..255 (the vendor library's cap)
//   RAD    direction of travel in the vehicle frame, measured from the
//          vehicle's RIGHT side towards its front: 0 = right, pi/2 = ahead,
//          pi = left, 3pi/2 = back (vendor's setCarRight/Advance/Left/Backoff)
//   OMEGA  rad/s, > 0 counter-clockwise seen from above (setCarRotateLeft)
// Ours: vehicle x forward, y left (REP 103), so rad = atan2(vx, -vy).
//
// The thesis' host formula (eq. 6-25..6-30) contains a mirror: with a
// counter-clockwise tracker frame it puts the vehicle's LEFT component where
// the vendor expects RIGHT. `mirror_lateral` reproduces that; whether the lab's
// tracker needs it depends on its handedness (DIGEST section 5), so it is a
// setting, with presets for both readings.

#include <string>
#include <string_view>

#include "core/result.hpp"
#include "core/twist2.hpp"
#include "protocol.h"

namespace mecanum {

struct LegacyConvention {
  bool mirror_lateral = false;                  ///< the line's "right" is the vehicle's left
  bool mirror_rotation = false;                 ///< the line's OMEGA > 0 is clockwise
  int max_speed = mecanum_fw::kLegacyMaxSpeed;  ///< mm/s, largest SPEED encode_legacy sends

  /// Vendor meaning, counter-clockwise world: the default.
  static LegacyConvention vendor() { return {}; }
  /// What the thesis' host script sends for the same motion (lateral axis mirrored).
  static LegacyConvention thesis() { return {true, false, mecanum_fw::kLegacyMaxSpeed}; }
};

struct LegacyCommand {
  int speed = 0;       ///< mm/s, 0..max_speed
  double rad = 0.0;    ///< [0, 2 pi), from the vehicle's right side (or left, mirrored)
  double omega = 0.0;  ///< rad/s
  bool operator==(const LegacyCommand&) const = default;
};

/// Body twist (vehicle frame) -> legacy command. When the translation exceeds
/// max_speed the whole twist (omega included) is scaled by one factor, so the
/// direction of travel and the turn/translation ratio survive the cap.
LegacyCommand encode_legacy(const LegacyConvention& conv, const Twist2& body);

/// Legacy command -> body twist (vehicle frame).
Twist2 decode_legacy(const LegacyConvention& conv, const LegacyCommand& cmd);

/// "SPEED:RAD:OMEGA" with 4 decimals, as the thesis sends it (no newline).
std::string format_legacy_line(const LegacyCommand& cmd);

/// Parses "SPEED:RAD:OMEGA" (a trailing "\n" or "\r\n" is allowed) with the
/// firmware's own parser (firmware/core/protocol.h), so the host accepts
/// exactly the lines the vehicle accepts: SPEED a whole number 0..255, RAD and
/// OMEGA plain decimals within +-100, no exponents, an optional *HH checksum.
Result<LegacyCommand> parse_legacy_line(std::string_view line);

}  // namespace mecanum
