#include "safety/heading_sweep.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace mecanum::safety {

TrajectoryState sweep_heading(const HeadingSweepConfig& cfg, TrajectoryState ref, double t) {
  if (!cfg.enabled || !(cfg.period > 0) || !(cfg.full_speed > 0) || !std::isfinite(t)) return ref;
  const Vec2 v = ref.velocity.linear();
  const double speed = v.norm();
  if (speed <= 0) return ref;
  // The path acceleration (along the velocity): how fast the swing grows or fades.
  const double accel = ref.acceleration.linear().dot(v) / speed;
  const double k = std::min(1.0, speed / cfg.full_speed);
  const double dk = speed < cfg.full_speed ? accel / cfg.full_speed : 0.0;
  const double w = 2.0 * std::numbers::pi / cfg.period;
  const double s = std::sin(w * t), c = std::cos(w * t);
  const double A = cfg.amplitude;
  ref.pose.phi += A * k * s;
  ref.velocity.omega += A * (dk * s + k * w * c);
  ref.acceleration.omega += A * (2.0 * dk * w * c - k * w * w * s);
  return ref;
}

}  // namespace mecanum::safety
