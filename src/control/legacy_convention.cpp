#include "control/legacy_convention.hpp"

#include <cmath>

#include <fmt/format.h>

#include "core/angle.hpp"
#include "protocol.h"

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
  Twist2 t;  // the vendor's meaning, computed by the firmware's own decoder
  mecanum_fw::legacy_body_twist<double>(cmd.speed, cmd.rad, cmd.omega, t.vx, t.vy, t.omega);
  if (conv.mirror_lateral) t.vy = -t.vy;
  if (conv.mirror_rotation) t.omega = -t.omega;
  return t;
}

std::string format_legacy_line(const LegacyCommand& cmd) {
  return fmt::format("{}:{:.4f}:{:.4f}", cmd.speed, cmd.rad, cmd.omega);
}

Result<LegacyCommand> parse_legacy_line(std::string_view line) {
  using R = Result<LegacyCommand>;
  if (line.ends_with('\n')) line.remove_suffix(1);
  if (line.size() > mecanum_fw::kMaxLine)
    return R::fail(fmt::format("legacy line longer than {} characters", mecanum_fw::kMaxLine));
  // The firmware's parser decides: one definition of what a legacy line is.
  mecanum_fw::Command c{};
  const uint8_t err = mecanum_fw::parse_line(line.data(), static_cast<uint8_t>(line.size()), c);
  if (err == mecanum_fw::kErrOutOfRange)
    return R::fail(fmt::format("SPEED must be 0..{} mm/s, |RAD| <= {} rad, |OMEGA| <= {} rad/s",
                               mecanum_fw::kLegacyMaxSpeed, mecanum_fw::kLegacyMaxRad,
                               mecanum_fw::kMaxOmega));
  if (err == mecanum_fw::kErrChecksum) return R::fail("the line's *HH checksum does not match");
  if (err != 0 || c.type != mecanum_fw::CommandType::kLegacy)
    return R::fail(
        "legacy line needs exactly three fields SPEED:RAD:OMEGA: SPEED a whole number, each a "
        "plain decimal (no exponent, at most 9 integer digits)");
  LegacyCommand cmd;
  cmd.speed = static_cast<int>(c.a);
  cmd.rad = c.b;
  cmd.omega = c.c;
  return R::ok(cmd);
}

}  // namespace mecanum
