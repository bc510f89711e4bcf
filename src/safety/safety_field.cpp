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

/// Distance from p to the cone of a sensor (0 inside it), within its range.
double cone_distance(const SonarView& s, Vec2 p) {
  const Vec2 o = s.pose.position();
  const double r = (p - o).norm();
  if (r > s.mount.range_max) return r - s.mount.range_max;
  if (in_cone(s.pose, s.mount.fov, s.mount.range_max, p)) return 0.0;
  double best = std::numeric_limits<double>::infinity();
  for (double side : {-0.5, 0.5}) {
    const Vec2 e = o + rotate({s.mount.range_max, 0.0}, s.pose.phi + side * s.mount.fov);
    const Vec2 d = e - o;
    const double f = std::clamp((p - o).dot(d) / d.norm_sq(), 0.0, 1.0);
    best = std::min(best, (p - (o + d * f)).norm());
  }
  return best;
}

}  // namespace

double stopping_distance(double v, double latency, double a_brake) {
  return v * latency + (a_brake > 0 ? v * v / (2.0 * a_brake) : 0.0);
}

double speed_for_distance(const SafetyFieldConfig& cfg, double distance, double a_brake) {
  if (!std::isfinite(distance)) return distance;
  return std::min(largest_speed(distance - cfg.margin, cfg.latency + cfg.warning_time, a_brake),
                  std::max(0.0, distance) / cfg.approach_time);
}

namespace {

/// The first moving track that comes within `clearance` of the vehicle while
/// it runs on at `speed` for `coast` + latency and then brakes to rest.
const Track* meets_while_stopping(const SafetyFieldConfig& cfg, const FieldInput& in, Vec2 u,
                                  double speed, double coast, double clearance,
                                  const std::vector<Track>& tracks) {
  const Vec2 c = in.pose.position();
  const double t_run = coast + cfg.latency;
  const double t_end = t_run + (in.a_brake > 0 ? speed / in.a_brake : 0.0);
  const double step = std::max(0.01, cfg.track_step);
  for (const Track& k : tracks) {
    // Only an obstacle that itself moves towards the vehicle.
    if (k.v.dot(c - k.at(in.t)) <= 0) continue;
    for (double tau = 0; tau <= t_end + 1e-9; tau += step) {
      const double b = std::max(0.0, tau - t_run);
      const double s = speed * std::min(tau, t_run) + speed * b - 0.5 * in.a_brake * b * b;
      const Vec2 vehicle = c + u * s;
      const Vec2 d = k.at(in.t + tau) - vehicle;
      if (d.norm() < clearance && d.dot(u) >= 0) return &k;
    }
  }
  return nullptr;
}

}  // namespace

SafetyAssessment assess(const SafetyFieldConfig& cfg, const FieldInput& in,
                        const std::vector<ObstaclePoint>& points,
                        const std::vector<SonarView>& sonars,
                        const std::vector<Track>& moving_tracks,
                        const std::vector<Track>& new_objects) {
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
    // How far the disc (with the lateral margin) travels before it meets the
    // point: a point beside the vehicle is farther than its s - R.
    const double free = std::max(0.0, s - std::sqrt(half_width * half_width - l * l));
    if (free < out.free_distance) {
      out.free_distance = free;
      out.reason = fmt::format("obstacle {:.0f} mm ahead", free);
    }
  }
  // The sensors responsible for this direction (vehicle frame).
  const double alpha = wrap_angle(u.angle() - in.pose.phi);
  const SonarView* nearest = responsible_sonar(sonars, alpha);
  bool seen = false;
  for (const SonarView& s : sonars)
    if (s.sees() && std::abs(angle_diff(alpha, s.mount.mount.phi)) <= 0.5 * s.mount.fov)
      seen = true;
  if (nearest && !nearest->sees()) {
    out.free_distance = 0;
    out.sensor_failed = true;
    out.reason = fmt::format("sonar 0x{:02x} {} (fail safe)", nearest->mount.address,
                             sonar_status_name(nearest->status));
  }
  out.speed_limit = speed_for_distance(cfg, out.free_distance, in.a_brake);
  if (cfg.limit_blind_sectors && !seen && out.free_distance > 0) {
    // How far along the direction of travel an obstacle of min_obstacle_radius
    // would reach into a live cone: from there on the way is sensed.
    const double horizon = R + stopping_distance(in.v_max, cfg.latency, in.a_brake) + cfg.margin +
                           in.v_max * cfg.approach_time;
    double sensed = horizon - R;
    for (double s = R; s <= horizon; s += 25.0) {
      const Vec2 p = c + u * s;
      bool covered = false;
      for (const SonarView& v : sonars)
        covered |= v.sees() && cone_distance(v, p) <= cfg.min_obstacle_radius;
      if (!covered) {
        sensed = s - R;
        break;
      }
    }
    sensed = std::max(sensed, cfg.blind_sensed_distance);
    const double blind =
        sensed >= horizon - R ? out.speed_limit : largest_speed(sensed, cfg.latency, in.a_brake);
    if (blind < out.speed_limit) {
      out.speed_limit = blind;
      out.blind = true;
      out.reason =
          fmt::format("blind sector (no sonar looks {:.0f} deg)", alpha * 180 / std::numbers::pi);
    }
  }
  // Moving obstacles: where they will be while the vehicle stops.
  bool track_stop = false;
  if (!moving_tracks.empty()) {
    const double clearance = half_width + cfg.track_margin;
    if (const Track* k = meets_while_stopping(cfg, in, u, v, 0.0, clearance, moving_tracks)) {
      track_stop = true;
      out.reason = fmt::format("obstacle approaching at {:.0f} mm/s", k->v.norm());
    } else if (const Track* w = meets_while_stopping(cfg, in, u, v, cfg.warning_time, clearance,
                                                     moving_tracks)) {
      // The largest speed at which warning_time more of travel still stops
      // clear of it (bisection; 0 when it comes to the vehicle anyway).
      double lo = 0.0, hi = v;
      for (int i = 0; i < 8; ++i) {
        const double mid = 0.5 * (lo + hi);
        if (meets_while_stopping(cfg, in, u, mid, cfg.warning_time, clearance, moving_tracks))
          hi = mid;
        else
          lo = mid;
      }
      if (lo < out.speed_limit) {
        out.speed_limit = lo;
        out.blind = false;
        out.reason = fmt::format("obstacle approaching at {:.0f} mm/s", w->v.norm());
      }
    }
  }
  // Newly seen objects: a walker from there could reach the way to rest in time?
  if (!track_stop && cfg.walker_speed > 0) {
    const double d_stop = stopping_distance(v, cfg.latency, in.a_brake);
    const double t_stop = cfg.latency + (in.a_brake > 0 ? v / in.a_brake : 0.0);
    const double reach = cfg.walker_speed * t_stop + half_width + cfg.track_margin;
    for (const Track& k : new_objects) {
      const Vec2 d = k.p - c;
      if (d.dot(u) < 0) continue;  // behind the centre: stopping does not help
      const double along = std::clamp(d.dot(u), 0.0, d_stop);
      if ((d - u * along).norm() < reach) {
        track_stop = true;
        out.new_object = true;
        out.reason =
            fmt::format("new obstacle {:.0f} mm away (a walker could reach the way)", d.norm() - R);
        break;
      }
    }
  }
  const double lp = stopping_distance(v, cfg.latency, in.a_brake) + cfg.margin;
  const double lw = std::max(lp + v * cfg.warning_time, v * cfg.approach_time);
  out.protective = rectangle(c, u, half_width, R + lp);
  out.warning = rectangle(c, u, half_width, R + lw);
  if (out.free_distance < lp || track_stop)
    out.verdict = SafetyAssessment::Verdict::kStop;
  else if (v > 1.05 * out.speed_limit)
    out.verdict = SafetyAssessment::Verdict::kSlow;
  return out;
}

}  // namespace mecanum::safety
