#include "safety/heading_sweep.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

namespace mecanum::safety {

TrajectoryState sweep_heading(const HeadingSweepConfig& cfg, TrajectoryState ref, double t,
                              double omega_max, double alpha_max, std::optional<Vec2> goal) {
  if (!cfg.enabled || !(cfg.period > 0) || !(cfg.full_speed > 0) || !std::isfinite(t)) return ref;
  const Vec2 v = ref.velocity.linear();
  const double speed = v.norm();
  if (speed <= 0) return ref;
  // The path acceleration (along the velocity): how fast the swing grows or fades.
  const double accel = ref.acceleration.linear().dot(v) / speed;
  double k = std::min(1.0, speed / cfg.full_speed);
  double dk = speed < cfg.full_speed ? accel / cfg.full_speed : 0.0;
  // Fading out near the goal (continuous: the reference's position is): the
  // vehicle arrives on the planned heading and docking starts settled.
  if (goal && cfg.fade_distance > 0) {
    const Vec2 to_goal = *goal - ref.pose.position();
    const double d = to_goal.norm();
    if (d <= cfg.settle_distance) return ref;
    if (d < cfg.settle_distance + cfg.fade_distance) {
      const double e = (d - cfg.settle_distance) / cfg.fade_distance;
      const double de = -v.dot(to_goal) / d / cfg.fade_distance;
      dk = dk * e + k * de;
      k *= e;
    }
  }
  const double w = 2.0 * std::numbers::pi / cfg.period;
  const double s = std::sin(w * t), c = std::cos(w * t);
  double A = cfg.amplitude;
  if (omega_max > 0) A = std::min(A, 0.5 * omega_max / w);
  if (alpha_max > 0) A = std::min(A, 0.95 * alpha_max / (w * w));
  ref.pose.phi += A * k * s;
  ref.velocity.omega += A * (dk * s + k * w * c);
  ref.acceleration.omega += A * (2.0 * dk * w * c - k * w * w * s);
  return ref;
}

}  // namespace mecanum::safety
