#include "safety/obstacle_tracks.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mecanum::safety {

void ObstacleTracker::observe(Vec2 p, double t, int sensor, Vec2 axis, Vec2 sensor_velocity) {
  const double sideways = std::abs(sensor_velocity.dot(Vec2{-axis.y, axis.x}));
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(t)) return;
  Track* best = nullptr;
  double best_d = std::numeric_limits<double>::infinity();
  for (Track& k : tracks_) {
    if (k.sensor != sensor) continue;
    const double dt = std::max(0.0, t - k.t);
    const double d = (k.at(t) - p).norm();
    // The gate grows with the time since the last echo (the obstacle may
    // have changed its mind), bounded by the fastest obstacle.
    if (d < cfg_.gate + 0.5 * cfg_.max_speed * std::min(dt, 0.5) && d < best_d) {
      best = &k;
      best_d = d;
    }
  }
  if (!best) {
    if (tracks_.size() >= cfg_.max_tracks) {
      // Bounded: the oldest track makes room.
      tracks_.erase(std::min_element(tracks_.begin(), tracks_.end(),
                                     [](const Track& a, const Track& b) { return a.t < b.t; }));
    }
    Track fresh;
    fresh.p = p;
    fresh.t = fresh.since = t;
    fresh.updates = 1;
    fresh.sensor = sensor;
    fresh.sweep = sideways;
    tracks_.push_back(fresh);
    return;
  }
  Track& k = *best;
  const double dt = std::max(0.0, t - k.t);
  const Vec2 predicted = k.at(t);
  const Vec2 residual = p - predicted;
  if (k.updates == 1 && dt >= cfg_.min_dt) {
    // Two-point start: the first velocity is the difference of the two echoes
    // (the filter from rest would take ~6 readings to reach a walker's speed).
    k.v = (p - k.p) / dt;
    k.p = p;
  } else {
    k.p = predicted + residual * cfg_.alpha;
    k.v = k.v + residual * (cfg_.beta / std::max(dt, cfg_.min_dt));
  }
  k.v = axis * k.v.dot(axis);
  const double speed = k.v.norm();
  if (speed > cfg_.max_speed) k.v = k.v * (cfg_.max_speed / speed);
  k.sweep = std::max(0.8 * k.sweep, sideways);
  k.t = std::max(k.t, t);
  ++k.updates;
}

void ObstacleTracker::update(double t) {
  for (Track& k : tracks_) {
    if (!is_moving(k)) continue;
    if (!k.moved || k.v.norm() > k.moving_v.norm()) k.moving_v = k.v;
    if (!k.moved) k.moving_from = k.p;
    k.moved = true;
    k.moving_p = k.p;
    k.moving_t = k.t;
  }
  std::erase_if(lost_, [&](const Track& k) { return t - k.moving_t > cfg_.lost_memory; });
  std::erase_if(tracks_, [&](const Track& k) {
    if (t - k.t <= cfg_.lifetime) return false;
    if (travelled(k) && t - k.moving_t <= cfg_.lost_memory) {
      // Bounded: the oldest lost one makes room.
      if (lost_.size() >= cfg_.max_tracks)
        lost_.erase(std::min_element(
            lost_.begin(), lost_.end(),
            [](const Track& a, const Track& b) { return a.moving_t < b.moving_t; }));
      lost_.push_back(k);
    }
    return true;
  });
}

std::vector<Track> ObstacleTracker::out_of_view_movers() const {
  std::vector<Track> out;
  auto last_moving_state = [&](const Track& k) {
    Track g = k;
    g.p = k.moving_p;
    g.v = k.moving_v;
    g.t = k.moving_t;
    out.push_back(g);
  };
  for (const Track& k : lost_) last_moving_state(k);
  for (const Track& k : tracks_)
    if (travelled(k) && !is_moving(k) && k.t - k.moving_t <= cfg_.lost_memory) last_moving_state(k);
  return out;
}

bool ObstacleTracker::travelled(const Track& k) const {
  return k.moved && (k.moving_p - k.moving_from).norm() >= cfg_.lost_min_travel;
}

bool ObstacleTracker::is_moving(const Track& k) const {
  return k.updates >= cfg_.min_updates && k.v.norm() >= cfg_.min_moving_speed + k.sweep;
}

const Track* approaching(const std::vector<Track>& tracks, Vec2 c, double t, double distance,
                         double horizon) {
  for (const Track& k : tracks) {
    const Vec2 p = k.at(t);
    const double vv = k.v.norm_sq();
    if (vv <= 0) continue;
    if ((p - c).norm() < distance) return &k;  // still beside the vehicle
    if (k.v.dot(c - p) <= 0) continue;
    // Closest approach of the straight line p + v tau to c, tau in [0, horizon].
    const double tau = std::clamp((c - p).dot(k.v) / vv, 0.0, horizon);
    if ((p + k.v * tau - c).norm() < distance) return &k;
  }
  return nullptr;
}

std::vector<Track> ObstacleTracker::unconfirmed() const {
  std::vector<Track> out;
  for (const Track& k : tracks_)
    if (k.updates < cfg_.min_updates) out.push_back(k);
  return out;
}

std::vector<Track> ObstacleTracker::moving() const {
  std::vector<Track> out;
  for (const Track& k : tracks_)
    if (is_moving(k)) out.push_back(k);
  return out;
}

}  // namespace mecanum::safety
