#include "safety/safety_field.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "core/angle.hpp"

namespace mecanum::safety {
namespace {

/// Largest v >= 0 with v^2 / (2 a) + v * b <= d.
double largest_speed(double d, double b, double a) {
  if (d <= 0 || a <= 0) return 0.0;
  return a * (-b + std::sqrt(b * b + 2.0 * d / a));
}

std::vector<Vec2> rectangle(Vec2 c, Vec2 u, double half_width, double length) {
  const Vec2 n{-u.y, u.x};
  return {c + n * half_width, c + n * half_width + u * length, c - n * half_width + u * length,
          c - n * half_width};
}

}  // namespace

double stopping_distance(double v, double latency, double a_brake) {
  return v * latency + (a_brake > 0 ? v * v / (2.0 * a_brake) : 0.0);
}

double speed_for_distance(const SafetyFieldConfig& cfg, double distance, double a_brake) {
  return largest_speed(distance - cfg.margin, cfg.latency + cfg.approach_time, a_brake);
}

SafetyAssessment assess(const SafetyFieldConfig& cfg, const FieldInput& in,
                        const std::vector<ObstaclePoint>& points,
                        const std::vector<SonarView>& sonars) {
  SafetyAssessment out;
  const double v = in.velocity.norm();
  if (v < cfg.min_speed || sonars.empty()) return out;
  const Vec2 u = in.velocity / v;
  const Vec2 n{-u.y, u.x};
  const Vec2 c = in.pose.position();
  const double R = in.vehicle_radius;
  const double half_width = R + cfg.lateral_margin;

  // Obstacle points in the corridor ahead.
  for (const ObstaclePoint& q : points) {
    const Vec2 d = q.p - c;
    const double s = d.dot(u), l = d.dot(n);
    if (s <= 0 || std::abs(l) > half_width) continue;
    const double free = std::max(0.0, s - R);
    if (free < out.free_distance) {
      out.free_distance = free;
      out.reason = fmt::format("obstacle {:.0f} mm ahead", free);
    }
  }
  // The sensors responsible for this direction (vehicle frame).
  const double alpha = wrap_angle(u.angle() - in.pose.phi);
  const SonarView* nearest = nullptr;
  bool seen = false;
  for (const SonarView& s : sonars) {
    const double off = std::abs(angle_diff(alpha, s.mount.mount.phi));
    if (!nearest || off < std::abs(angle_diff(alpha, nearest->mount.mount.phi))) nearest = &s;
    if (s.sees() && off <= 0.5 * s.mount.fov) seen = true;
  }
  if (nearest && !nearest->sees()) {
    out.free_distance = 0;
    out.reason = fmt::format("sonar 0x{:02x} {} (fail safe)", nearest->mount.address,
                             sonar_status_name(nearest->status));
  }
  out.speed_limit = speed_for_distance(cfg, out.free_distance, in.a_brake);
  if (!seen && out.free_distance > 0) {
    const double blind = largest_speed(cfg.blind_sensed_distance, cfg.latency, in.a_brake);
    if (blind < out.speed_limit) {
      out.speed_limit = blind;
      out.reason = fmt::format("blind sector (no sonar looks {:.0f} deg)", alpha * 180 / std::numbers::pi);
    }
  }
  const double lp = stopping_distance(v, cfg.latency, in.a_brake) + cfg.margin;
  const double lw = lp + v * cfg.approach_time;
  out.protective = rectangle(c, u, half_width, R + lp);
  out.warning = rectangle(c, u, half_width, R + lw);
  if (out.free_distance < lp)
    out.verdict = SafetyAssessment::Verdict::kStop;
  else if (v > 1.02 * out.speed_limit)
    out.verdict = SafetyAssessment::Verdict::kSlow;
  return out;
}

}  // namespace mecanum::safety
