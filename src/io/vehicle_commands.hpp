#pragma once
// The host's command lines for the firmware protocol (docs/protocol.md), framed
// with the firmware core's own checksum function (firmware/core/protocol.h) so
// the two cannot drift. Header-only: anything that needs a command line (the
// vehicle link, tests, tools) gets byte-identical lines without linking io.

#include <array>
#include <charconv>
#include <cstdint>
#include <string>
#include <string_view>

#include "core/twist2.hpp"
#include "protocol.h"

namespace mecanum::io {

/// Limits of `V vx vy omega` in the firmware's parser (values beyond are error:3).
inline constexpr double kMaxLinearCommand = 5000.0;  ///< mm/s
inline constexpr double kMaxAngularCommand = 100.0;  ///< rad/s

/// "line*HH": the XOR checksum the firmware checks (a corrupted line is then error:5, never an
/// action). `line` must be shorter than the firmware's line limit; no newline is added.
inline std::string with_checksum(std::string_view line) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  const std::uint8_t x =
      mecanum_fw::line_checksum(line.data(), static_cast<std::uint8_t>(line.size()));
  std::string out(line);
  out += '*';
  out += kHex[x >> 4];
  out += kHex[x & 0xF];
  return out;
}

/// "V vx vy omega*HH" (vehicle frame, mm/s and rad/s; without the newline). Values are clamped to
/// the firmware's ranges and printed with the digits its parser accepts (1 decimal for mm/s, 4 for
/// rad/s); locale-independent.
inline std::string velocity_line(const Twist2& body) {
  auto clamp = [](double v, double lim) { return v > lim ? lim : (v < -lim ? -lim : v); };
  std::string line = "V";
  auto append = [&line](double v, int decimals) {
    std::array<char, 32> buf{};
    const auto r =
        std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::fixed, decimals);
    line += ' ';
    line.append(buf.data(), r.ptr);
  };
  append(clamp(body.vx, kMaxLinearCommand), 1);
  append(clamp(body.vy, kMaxLinearCommand), 1);
  append(clamp(body.omega, kMaxAngularCommand), 4);
  return with_checksum(line);
}

}  // namespace mecanum::io
