#include "safety/obstacle_layer.hpp"

#include <algorithm>
#include <cmath>

#include "core/angle.hpp"
#include "core/frames.hpp"

namespace mecanum::safety {

ObstacleLayer::ObstacleLayer(std::vector<SonarMount> mounts, ObstacleLayerConfig cfg,
                             StaticDistance static_distance)
    : mounts_(std::move(mounts)),
      cfg_(cfg),
      static_distance_(std::move(static_distance)),
      sensors_(mounts_.size()),
      tracker_(cfg_.tracks) {
  views_.resize(mounts_.size());
  for (std::size_t i = 0; i < mounts_.size(); ++i) views_[i].mount = mounts_[i];
}

void ObstacleLayer::clear_cone(const Pose2& sensor, double fov, double range) {
  // Widened by the tracks' view edge (the heading estimate's error, the beam's soft
  // edge): an arc's own edge points lie at the half angle of the pose it was taken
  // with, and the next reading's pose differs by the estimate's noise; left standing,
  // they were remembered unseen and held a vehicle 8 s after a box had gone.
  fov += 2.0 * cfg_.tracks.view_edge;
  std::erase_if(points_, [&](const ObstaclePoint& q) { return in_cone(sensor, fov, range, q.p); });
  std::erase_if(expired_, [&](const ObstaclePoint& q) { return in_cone(sensor, fov, range, q.p); });
  std::erase_if(unseen_standing_,
                [&](const ObstaclePoint& q) { return in_cone(sensor, fov, range, q.p); });
}

void ObstacleLayer::add_report(double t_report, const std::vector<SonarReading>& readings,
                               const PoseAt& pose_at) {
  if (readings.size() != mounts_.size()) return;
  if (first_report_t_ < 0) first_report_t_ = t_report;
  for (std::size_t i = 0; i < mounts_.size(); ++i) {
    const SonarReading& r = readings[i];
    Sensor& s = sensors_[i];
    const SonarMount& m = mounts_[i];
    s.last = r;
    s.ever = true;
    if (r.kind == SonarReading::Kind::kDead || !std::isfinite(r.age_s) || r.age_s < 0) continue;
    const double taken = t_report - r.age_s;
    // The firmware repeats its newest reading in every report (older each
    // time): the same capture time is the same reading.
    if (std::abs(taken - s.taken_t) < 0.005) continue;
    s.taken_t = taken;
    s.good_t = std::max(s.good_t, taken);
    const Pose2 sensor = compose(pose_at(taken), m.mount);
    if (r.kind == SonarReading::Kind::kNoEcho || !std::isfinite(r.range_mm)) {
      clear_cone(sensor, m.fov, m.range_max);
      continue;
    }
    const double range = std::clamp(r.range_mm, m.range_min, m.range_max);
    const double noise = 0.01 * range + 5.0;
    // Nothing nearer than the echo (the sensor reports the nearest one).
    clear_cone(sensor, m.fov, std::max(0.0, range - noise - cfg_.static_tolerance));
    std::vector<Vec2> arc;
    const int n = std::max(1, cfg_.arc_points);
    bool explained = false;
    for (int k = 0; k < n; ++k) {
      const double a = n == 1 ? 0.0 : m.fov * (static_cast<double>(k) / (n - 1) - 0.5);
      const Vec2 p = sensor.position() + rotate({range, 0.0}, sensor.phi + a);
      if (static_distance_ && static_distance_(p) <= cfg_.static_tolerance + noise)
        explained = true;
      arc.push_back(p);
    }
    if (explained) {
      ++explained_;
      continue;
    }
    auto near_arc = [&](const ObstaclePoint& q) {
      if (q.t > taken - cfg_.seen_before_age) return false;
      return std::any_of(arc.begin(), arc.end(),
                         [&](Vec2 a) { return (a - q.p).norm() < cfg_.seen_before_distance; });
    };
    const bool seen_before = std::any_of(points_.begin(), points_.end(), near_arc) ||
                             std::any_of(expired_.begin(), expired_.end(), near_arc);
    const double standing_band = cfg_.standing_sigmas * noise + cfg_.standing_slack;
    auto on_standing_point = [&](const ObstaclePoint& q) {
      if (q.t > taken - cfg_.seen_before_age) return false;
      const Vec2 d = q.p - sensor.position();
      return std::abs(d.norm() - range) <= standing_band &&
             std::abs(angle_diff(d.angle(), sensor.phi)) <= 0.5 * m.fov + cfg_.tracks.view_edge;
    };
    const bool on_standing =
        cfg_.standing_echoes && (std::any_of(points_.begin(), points_.end(), on_standing_point) ||
                                 std::any_of(expired_.begin(), expired_.end(), on_standing_point));
    for (const Vec2& p : arc) points_.push_back({p, taken, false});
    // The vehicle's translation only: a turn on the spot (the heading's swing
    // across the blind sectors, heading_sweep.hpp) slides the cone along an
    // object but hardly changes a convex object's range.
    const Vec2 moved = pose_at(taken).position() - pose_at(taken - 0.1).position();
    const double share = static_cast<int>(i) == watched_ ? cfg_.tracks.watched_slide_share : 1.0;
    // A mover's echoes mark where it passed, not something standing: the arcs in
    // this cone up to a gate beyond it since its track began (the first ones came
    // before it was known to move) are never remembered unseen.
    if (const Track* k = tracker_.observe_echo(Echo{sensor, range, m.fov, seen_before, on_standing},
                                               taken, static_cast<int>(i), moved * (share / 0.1)))
      for (ObstaclePoint& q : points_)
        if (q.t >= k->since &&
            in_cone(sensor, m.fov + 2.0 * cfg_.tracks.view_edge, range + cfg_.tracks.gate, q.p))
          q.mover = true;
  }
  if (points_.size() > cfg_.max_points)
    points_.erase(points_.begin(),
                  points_.begin() + static_cast<long>(points_.size() - cfg_.max_points));
}

std::vector<Track> ObstacleLayer::new_objects(double known_age, double near) const {
  std::vector<Track> out;
  for (const Track& k : tracker_.unconfirmed()) {
    auto near_older = [&](const ObstaclePoint& q) {
      return q.t < k.since - known_age && (q.p - k.p).norm() < near;
    };
    const bool known = std::any_of(points_.begin(), points_.end(), near_older) ||
                       std::any_of(expired_.begin(), expired_.end(), near_older);
    if (!known) out.push_back(k);
  }
  return out;
}

void ObstacleLayer::update(double t, const Pose2& pose) {
  for (const ObstaclePoint& q : points_) {
    if (t - q.t <= cfg_.point_lifetime || cfg_.known_memory <= 0) continue;
    expired_.push_back(q);
    // Where a mover passed: not something standing (add_report).
    if (q.mover) continue;
    // A newer point of the same place still lives: it stands for the place (and is
    // judged when it expires); no copy per reading of a standing object (the hot
    // path: every unseen point is in every reading's clearing). Bounded: each point
    // is judged once, against at most max_points others.
    if (std::any_of(points_.begin(), points_.end(), [&](const ObstaclePoint& o) {
          return t - o.t <= cfg_.point_lifetime && (o.p - q.p).norm() <= cfg_.stood_distance;
        }))
      continue;
    unseen_standing_.push_back(q);
  }
  std::erase_if(points_, [&](const ObstaclePoint& q) { return t - q.t > cfg_.point_lifetime; });
  for (std::vector<ObstaclePoint>* v : {&expired_, &unseen_standing_}) {
    std::erase_if(*v, [&](const ObstaclePoint& q) { return t - q.t > cfg_.known_memory; });
    if (v->size() > cfg_.max_points)
      v->erase(v->begin(), v->begin() + static_cast<long>(v->size() - cfg_.max_points));
  }
  tracker_.update(t);
  const double stale_after = cfg_.stale_cycles * cfg_.sonar_cycle;
  for (std::size_t i = 0; i < mounts_.size(); ++i) {
    const Sensor& s = sensors_[i];
    SonarView& v = views_[i];
    v.pose = compose(pose, mounts_[i].mount);
    v.range.reset();
    v.age_s = s.ever ? t - s.good_t : 0.0;
    if (s.ever && s.last.kind == SonarReading::Kind::kDead) {
      v.status = SonarStatus::kDead;
    } else if (!s.ever || t - s.good_t > stale_after) {
      v.status = SonarStatus::kStale;
    } else if (s.last.kind == SonarReading::Kind::kRange) {
      v.status = SonarStatus::kEcho;
      v.range = s.last.range_mm;
    } else {
      v.status = SonarStatus::kClear;
    }
    if (!s.ever) v.age_s = 0;
    // The firmware reports a sensor it has not pinged yet as dead: after start-up a
    // round (~0.2 s) passes before each has answered. Failed: it answered once, or
    // it still has not four stale times after the first report.
    v.reported =
        s.good_t > -1e299 || (first_report_t_ >= 0 && t - first_report_t_ > 4.0 * stale_after);
  }
}

}  // namespace mecanum::safety
