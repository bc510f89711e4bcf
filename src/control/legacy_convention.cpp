#include "control/legacy_convention.hpp"

#include <charconv>
#include <cmath>

#include <fmt/format.h>

#include "core/angle.hpp"

namespace mecanum {

LegacyCommand encode_legacy(const LegacyConvention& conv, const Twist2& body) {
  const double speed = std::hypot(body.vx, body.vy);
  const double scale = speed > conv.max_speed ? conv.max_speed / speed : 1.0;
  const double forward = body.vx * scale;
  const double right = (conv.mirror_lateral ? body.vy : -body.vy) * scale;
  LegacyCommand cmd;
  cmd.speed = static_cast<int>(std::lround(std::min(speed * scale, double(conv.max_speed))));
  cmd.rad = cmd.speed == 0 ? kPi / 2 : wrap_angle_positive(std::atan2(forward, right));
  cmd.omega = (conv.mirror_rotation ? -body.omega : body.omega) * scale;
  return cmd;
}

Twist2 decode_legacy(const LegacyConvention& conv, const LegacyCommand& cmd) {
  const double forward = cmd.speed * std::sin(cmd.rad);
  const double right = cmd.speed * std::cos(cmd.rad);
  return {forward, conv.mirror_lateral ? right : -right,
          conv.mirror_rotation ? -cmd.omega : cmd.omega};
}

std::string format_legacy_line(const LegacyCommand& cmd) {
  return fmt::format("{}:{:.4f}:{:.4f}", cmd.speed, cmd.rad, cmd.omega);
}

namespace {

// Parses one whole field as T; false on empty field, junk or out-of-range.
template <typename T>
bool parse_field(std::string_view s, T& out) {
  if (s.empty()) return false;
  if (s.front() == '+') s.remove_prefix(1);  // from_chars rejects a leading '+'
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc{} && end == s.data() + s.size();
}

}  // namespace

Result<LegacyCommand> parse_legacy_line(std::string_view line, int max_speed) {
  using R = Result<LegacyCommand>;
  if (line.ends_with('\n')) line.remove_suffix(1);
  if (line.ends_with('\r')) line.remove_suffix(1);
  const auto c1 = line.find(':');
  const auto c2 = c1 == std::string_view::npos ? c1 : line.find(':', c1 + 1);
  if (c2 == std::string_view::npos || line.find(':', c2 + 1) != std::string_view::npos)
    return R::fail("legacy line needs exactly three fields SPEED:RAD:OMEGA");
  LegacyCommand cmd;
  if (!parse_field(line.substr(0, c1), cmd.speed))
    return R::fail("SPEED must be an integer (mm/s)");
  if (cmd.speed < 0 || cmd.speed > max_speed)
    return R::fail(fmt::format("SPEED {} outside 0..{} mm/s", cmd.speed, max_speed));
  if (!parse_field(line.substr(c1 + 1, c2 - c1 - 1), cmd.rad) || !std::isfinite(cmd.rad))
    return R::fail("RAD must be a finite number (rad)");
  if (!parse_field(line.substr(c2 + 1), cmd.omega) || !std::isfinite(cmd.omega))
    return R::fail("OMEGA must be a finite number (rad/s)");
  return R::ok(cmd);
}

}  // namespace mecanum
