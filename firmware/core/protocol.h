#pragma once
// The vehicle's line protocol (docs/protocol.md): parsing of one line into a
// command, and the number formatting used in replies. Pure functions, no I/O,
// no heap: the same code runs on the AVR, in the simulator and in host tests,
// so the host's protocol client and the firmware cannot drift apart.

#include <math.h>
#include <stdint.h>

namespace mecanum_fw {

static const uint8_t kMaxLine = 63;  ///< characters before the newline

// Command ranges (docs/protocol.md): the firmware refuses anything outside
// with kErrOutOfRange; the host's encoders and decoders use the same numbers.
static const uint8_t kLegacyMaxSpeed = 255;  ///< SPEED of the legacy line, mm/s (whole number)
static const float kLegacyMaxRad = 100.0f;   ///< |RAD| of the legacy line, rad
static const float kMaxOmega = 100.0f;       ///< |OMEGA| of the legacy line and of V, rad/s
static const float kMaxLinear = 5000.0f;     ///< |vx|, |vy| of V, mm/s

/// Reply codes of `error:N`.
enum ErrorCode : uint8_t {
  kErrUnknownCommand = 1,   ///< first character names no command
  kErrBadNumber = 2,        ///< a field is not a number, or fields are missing or extra
  kErrOutOfRange = 3,       ///< a number outside its range (e.g. SPEED > 255)
  kErrLineTooLong = 4,      ///< more than kMaxLine characters; the line was dropped
  kErrChecksum = 5,         ///< `*HH` present and wrong
  kErrAlarm = 6,            ///< motion refused: the alarm is latched (send $X)
  kErrUnknownSetting = 7,   ///< $N with N not a setting
  kErrSettingRejected = 8,  ///< value outside the setting's range or inconsistent
  kErrBadCharacter = 9,     ///< a byte outside printable ASCII (or lost to an overrun); dropped
  kErrBusy = 10,            ///< settings change refused: allowed only with the vehicle at rest
};

enum class CommandType : uint8_t {
  kNone,          ///< empty line: ignored, no reply
  kLegacy,        ///< SPEED:RAD:OMEGA (the thesis' line)
  kVelocity,      ///< V vx vy omega (vehicle frame)
  kStop,          ///< S: controlled stop (ramped), not latched
  kStatus,        ///< ? as a line (same as the real-time '?')
  kUnlock,        ///< $X
  kListSettings,  ///< $$
  kSetSetting,    ///< $N=value
  kVersion,       ///< $I
  kDefaults,      ///< $RST: restore factory settings
};

struct Command {
  CommandType type;
  float a, b, c;    ///< legacy: speed, rad, omega; velocity: vx, vy, omega; setting: value in a
  uint8_t setting;  ///< $N
};

/// The legacy line's meaning (the vendor's, docs/conventions.md): RAD is the
/// direction of travel measured from the vehicle's right side towards its
/// front (pi/2 = ahead), OMEGA counter-clockwise. Body twist in the vehicle
/// frame (x forward, y left). Shared by the firmware (Real = float) and the
/// host's decoder (Real = double), so both read a line the same way.
template <typename Real>
inline void legacy_body_twist(Real speed, Real rad, Real omega, Real& vx, Real& vy, Real& w) {
  vx = speed * static_cast<Real>(sin(rad));
  vy = -speed * static_cast<Real>(cos(rad));
  w = omega;
}

/// Parses one line (without the newline; a trailing '\r' is ignored).
/// Returns 0 and fills `out`, or an ErrorCode.
uint8_t parse_line(const char* line, uint8_t len, Command& out);

/// Parses a decimal number [+-]digits[.digits] from [p, end); advances p.
bool parse_number(const char*& p, const char* end, float& out);

/// Writes v with `decimals` (0..4) digits after the point into buf (NUL-terminated);
/// returns the length. buf needs 16 bytes. Non-finite values, and values whose
/// scaled magnitude exceeds 2e9, print as "nan".
uint8_t format_number(char* buf, float v, uint8_t decimals);

/// Writes `scaled` / 10^decimals in decimal (e.g. 1363, 4 -> "0.1363") into
/// buf (NUL-terminated; 16 bytes); returns the length. Integer arithmetic only:
/// the AVR has no FPU and float formatting costs flash and time.
uint8_t format_fixed(char* buf, int32_t scaled, uint8_t decimals);

/// XOR of the bytes, as used by the optional `*HH` line checksum.
uint8_t line_checksum(const char* s, uint8_t len);

}  // namespace mecanum_fw
