#include "kinematics/mecanum.hpp"

#include <cmath>

namespace mecanum {
namespace {

mecanum_fw::MecanumGeometry<double> geometry(const MecanumConfig& cfg) {
  mecanum_fw::MecanumGeometry<double> g{};
  g.half_base = cfg.half_base;
  g.half_span = cfg.half_span;
  g.wheel_limit = cfg.wheel_limit;
  for (std::size_t i = 0; i < 4; ++i) {
    g.channel_wheel[i] = cfg.order[i];
    g.channel_sign[i] = static_cast<int8_t>(cfg.sign[i] < 0 ? -1 : 1);
  }
  return g;
}

}  // namespace

Result<MecanumConfig> mecanum_config(const mecanum_fw::Settings& s) {
  uint8_t wheel[4];
  int8_t sign[4];
  if (!mecanum_fw::settings_channels(s, wheel, sign))
    return Result<MecanumConfig>::fail(
        "firmware settings: the channel order ($13) must name each wheel exactly once");
  MecanumConfig cfg;
  cfg.half_base = s.half_base;
  cfg.half_span = s.half_span;
  cfg.wheel_diameter = s.wheel_diameter;
  cfg.wheel_limit = s.wheel_limit;
  cfg.counts_per_rev = s.counts_per_rev;
  for (std::size_t i = 0; i < 4; ++i) {
    cfg.order[i] = static_cast<WheelPosition>(wheel[i]);
    cfg.sign[i] = sign[i];
  }
  if (const std::string e = cfg.validate(); !e.empty())
    return Result<MecanumConfig>::fail("firmware settings: " + e);
  return Result<MecanumConfig>::ok(cfg);
}

MecanumConfig MecanumConfig::nexus_vendor() {
  mecanum_fw::Settings s;
  mecanum_fw::settings_defaults(s);
  return *mecanum_config(s);  // the factory settings are valid (tested)
}

std::string MecanumConfig::validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(half_base)) return "half_base must be a positive length in mm";
  if (!positive(half_span)) return "half_span must be a positive length in mm";
  if (!positive(wheel_diameter)) return "wheel_diameter must be a positive length in mm";
  if (!positive(wheel_limit)) return "wheel_limit must be a positive speed in mm/s";
  if (!positive(counts_per_rev)) return "counts_per_rev must be a positive count";
  std::array<int, 4> seen{};
  for (std::size_t i = 0; i < 4; ++i) {
    if (order[i] > mecanum_fw::kRearRight) return "wheel order names an unknown wheel";
    if (++seen[order[i]] > 1) return "wheel order must name each wheel exactly once";
    if (sign[i] != 1 && sign[i] != -1) return "wheel signs must be +1 or -1";
  }
  return {};
}

WheelSpeeds inverse_kinematics(const MecanumConfig& cfg, const Twist2& body) {
  WheelSpeeds w{};
  mecanum_fw::mecanum_inverse(geometry(cfg), body.vx, body.vy, body.omega, w.data());
  return w;
}

Twist2 forward_kinematics(const MecanumConfig& cfg, const WheelSpeeds& wheels) {
  Twist2 t;
  mecanum_fw::mecanum_forward(geometry(cfg), wheels.data(), t.vx, t.vy, t.omega);
  return t;
}

double saturation_scale(const MecanumConfig& cfg, const Twist2& body) {
  return mecanum_fw::mecanum_saturation_scale(geometry(cfg), body.vx, body.vy, body.omega);
}

double rotation_headroom_scale(const MecanumConfig& cfg, const Twist2& body) {
  return mecanum_fw::mecanum_rotation_headroom_scale(geometry(cfg), body.vx, body.vy, body.omega);
}

Twist2 saturate(const MecanumConfig& cfg, const Twist2& body) {
  return body * saturation_scale(cfg, body);
}

}  // namespace mecanum
