#include "safety/heading_sweep.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

#include "core/angle.hpp"
#include "trajectory/profile1d.hpp"

namespace mecanum::safety {

namespace {

/// The amplitude a scene's rotation limits leave: the swing alone needs at most
/// half of omega_max and 95 % of alpha_max (0: unbounded).
double limited(double amplitude, double w, double omega_max, double alpha_max) {
  if (omega_max > 0) amplitude = std::min(amplitude, 0.5 * omega_max / w);
  if (alpha_max > 0) amplitude = std::min(amplitude, 0.95 * alpha_max / (w * w));
  return amplitude;
}

/// Smootherstep from `since` over T: its value and first two derivatives at t.
struct Blend {
  double b = 1, db = 0, ddb = 0;
};
Blend blend_at(double t, double since, double T) {
  if (!(T > 0)) return {};
  const double u = std::clamp((t - since) / T, 0.0, 1.0);
  return {u * u * u * (10.0 + u * (6.0 * u - 15.0)), 30.0 * u * u * (1.0 - u) * (1.0 - u) / T,
          60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / (T * T)};
}

TrajectoryState add_turn(TrajectoryState ref, double t, const HeadingTurn& turn) {
  const TurnState k = turn_at(turn, t);
  ref.pose.phi += k.angle;
  ref.velocity.omega += k.rate;
  ref.acceleration.omega += k.accel;
  return ref;
}

}  // namespace

std::optional<AttentionTarget> attention_offset(const HeadingSweepConfig& cfg,
                                                const TrajectoryState& ref, double turn,
                                                const std::vector<SonarView>& sonars,
                                                const std::vector<ObstaclePoint>& points) {
  if (!cfg.enabled || !cfg.attention) return std::nullopt;
  const Vec2 v = ref.velocity.linear();
  if (!(v.norm() > 0)) return std::nullopt;
  const double travel = std::atan2(v.y, v.x);  // world
  // The cone that looks where the vehicle goes.
  const double travel_vehicle = angle_diff(travel, ref.pose.phi + turn);
  const SonarView* front = responsible_sonar(sonars, travel_vehicle);
  if (!front || !front->sees()) return std::nullopt;
  const double off_axis = angle_diff(travel_vehicle, front->mount.mount.phi);
  // The nearest standing point on the bearings a walker on a collision course keeps.
  double nearest = cfg.attention_range;
  double side = 0;  // +1: left of the travel
  for (const ObstaclePoint& q : points) {
    const Vec2 rel = q.p - ref.pose.position();
    const double d = rel.norm();
    if (!(d < nearest) || d <= 0) continue;
    const double b = angle_diff(std::atan2(rel.y, rel.x), travel);
    if (std::abs(b) < cfg.attention_band_min || std::abs(b) > cfg.attention_band_max) continue;
    nearest = d;
    side = b > 0 ? 1.0 : -1.0;
  }
  if (side == 0) return std::nullopt;
  const SonarView* watcher =
      responsible_sonar(sonars, travel_vehicle + side * 0.5 * std::numbers::pi);
  if (!watcher || watcher == front || !watcher->sees()) return std::nullopt;
  // Turned away from the object's side: its side cone's axis comes nearer the travel,
  // the front cone's axis leaves it by as much (to the other side). A travel far off
  // the front cone's axis (a diagonal) would need more than the swing turns: the swing
  // is what lets any cone see such a travel.
  const double offset = off_axis - side * cfg.attention_angle;
  if (std::abs(offset) > cfg.amplitude) return std::nullopt;
  return AttentionTarget{offset, static_cast<std::size_t>(watcher - sonars.data()),
                         side > 0 ? 1 : -1};
}

AxisLimits turn_limits(const Limits& scene, const MecanumConfig& wheels, double wheel_share) {
  AxisLimits lim = scene.rotation();
  // The rotation on the spot the wheels allow: a probe rate far above any limit, scaled
  // down by the factor that brings every wheel within its limit.
  constexpr double kProbe = 1e3;  // rad/s
  const double spot = kProbe * saturation_scale(wheels, Twist2{0.0, 0.0, kProbe});
  if (spot > 0) lim.v = std::min(lim.v, wheel_share * spot);
  return lim;
}

HeadingTurn make_turn(double from, double to, double since, const AxisLimits& limits) {
  HeadingTurn turn{from, to, since, {}};
  if (to != from) turn.angle = rest_to_rest(to - from, limits);
  return turn;
}

TurnState turn_at(const HeadingTurn& turn, double t) {
  if (turn.angle.segments().empty()) return {t >= turn.since ? turn.to : turn.from, 0, 0};
  if (!(t > turn.since)) return {turn.from, 0, 0};
  const AxisState s = turn.angle.at(t - turn.since);
  return {turn.from + s.p, s.v, s.a};
}

SweepShape choose_sweep(const HeadingSweepConfig& cfg, const std::vector<SonarView>& sonars,
                        double omega_max, double alpha_max, double turn) {
  const SweepShape normal = cfg.normal();
  if (!cfg.follow_dead_sensors || !(cfg.period > 0)) return normal;
  const double w = 2.0 * std::numbers::pi / cfg.period;
  constexpr double kDeg = std::numbers::pi / 180.0;
  // Bearings (off the direction of travel, which is the planned heading's frame
  // here: the swing is what turns the vehicle away from it) that some cone sees
  // at some phase of the swing.
  // Over a period the swing takes every heading in [C - A, C + A]: a cone sees a
  // bearing at some time when it lies within A + fov / 2 of the cone's axis at C.
  auto covered = [&](const SweepShape& shape) {
    const double A = limited(shape.amplitude, w, omega_max, alpha_max);
    int n = 0;
    for (int b = -100; b <= 100; b += 5) {
      bool seen = false;
      for (const SonarView& v : sonars)
        seen = seen || (v.sees() &&
                        std::abs(angle_diff(b * kDeg, shape.centre + turn + v.mount.mount.phi)) <=
                            A + 0.5 * v.mount.fov);
      n += seen ? 1 : 0;
    }
    return n;
  };
  // A swing that turns the direction of travel into the sector of a sensor that does
  // not see (the one whose axis is nearest) would drive where nothing looks: the
  // fields stop it. Only shapes that keep the travel in seeing sectors are chosen.
  auto keeps_travel_seen = [&](const SweepShape& shape) {
    const double A = limited(shape.amplitude, w, omega_max, alpha_max);
    for (int k = -8; k <= 8; ++k) {
      const double travel = -(shape.centre + turn + A * k / 8.0);  // in the vehicle frame
      const SonarView* s = responsible_sonar(sonars, travel);
      if (s && !s->sees()) return false;
    }
    return true;
  };
  SweepShape best = normal;
  int best_n = covered(normal);
  for (int c = 15; c <= 90; c += 15)
    for (const int sign : {1, -1}) {
      const SweepShape shape{sign * c * kDeg, cfg.degraded_amplitude};
      if (!keeps_travel_seen(shape)) continue;
      const int n = covered(shape);
      if (n > best_n) {  // strictly more: the nearer centre wins a tie
        best = shape;
        best_n = n;
      }
    }
  return best;
}

TrajectoryState sweep_heading(const HeadingSweepConfig& cfg, TrajectoryState ref, double t,
                              double omega_max, double alpha_max, std::optional<Vec2> goal,
                              const SweepSchedule& schedule, const HeadingTurn& turn,
                              const Attention& attention) {
  if (!cfg.enabled || !std::isfinite(t)) return ref;
  ref = add_turn(ref, t, turn);
  if (!(cfg.full_speed > 0)) return ref;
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
  if (!(cfg.period > 0)) return ref;
  const double w = 2.0 * std::numbers::pi / cfg.period;
  const double sn = std::sin(w * t), cs = std::cos(w * t);
  // The shape at t: its centre C and amplitude A, and their rates while a change
  // blends in (smootherstep b over change_time: the heading, its rate and its
  // acceleration stay continuous).
  const SweepShape to = schedule.to.value_or(cfg.normal());
  const SweepShape from = schedule.from.value_or(to);
  const double A1 = limited(to.amplitude, w, omega_max, alpha_max);
  const double A0 = limited(from.amplitude, w, omega_max, alpha_max);
  const auto [b, db, ddb] = blend_at(t, schedule.since, cfg.change_time);
  const double dC = to.centre - from.centre, dA = A1 - A0;
  const double C = from.centre + b * dC, A = A0 + b * dA;
  // The swing S = C + A sin(w t), blended with the attention's held offset H by its
  // weight a: X = S + a (H - S).
  const double S = C + A * sn;
  const double dS = db * dC + db * dA * sn + A * w * cs;
  const double ddS = ddb * dC + ddb * dA * sn + 2.0 * db * dA * w * cs - A * w * w * sn;
  Blend a = blend_at(t, attention.since, cfg.attention_blend);
  if (!attention.on) a = {1.0 - a.b, -a.db, -a.ddb};
  const double H = attention.offset;
  // psi = k X; the rate of dk is left out (the path acceleration changes in steps).
  const double X = S + a.b * (H - S);
  const double dX = dS + a.db * (H - S) - a.b * dS;
  const double ddX = ddS + a.ddb * (H - S) - 2.0 * a.db * dS - a.b * ddS;
  ref.pose.phi += k * X;
  ref.velocity.omega += dk * X + k * dX;
  ref.acceleration.omega += 2.0 * dk * dX + k * ddX;
  return ref;
}
}  // namespace mecanum::safety
