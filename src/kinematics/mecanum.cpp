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

MecanumConfig MecanumConfig::nexus_vendor() {
  MecanumConfig cfg;
  cfg.order = {mecanum_fw::kFrontLeft, mecanum_fw::kRearLeft, mecanum_fw::kRearRight,
               mecanum_fw::kFrontRight};
  cfg.sign = {1, 1, -1, -1};
  return cfg;
}

std::string MecanumConfig::validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(half_base)) return "half_base must be a positive length in mm";
  if (!positive(half_span)) return "half_span must be a positive length in mm";
  if (!positive(wheel_diameter)) return "wheel_diameter must be a positive length in mm";
  if (!positive(wheel_limit)) return "wheel_limit must be a positive speed in mm/s";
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

Twist2 saturate(const MecanumConfig& cfg, const Twist2& body) {
  return body * saturation_scale(cfg, body);
}

}  // namespace mecanum
