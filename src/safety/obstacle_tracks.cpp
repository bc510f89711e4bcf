#include "safety/obstacle_tracks.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/angle.hpp"
#include "core/frames.hpp"

namespace mecanum::safety {
namespace {

/// The reading `e` looked at q and saw it free: inside its cone (widened by
/// `edge`) nearer than its range less `tolerance`.
bool seen_free(const Echo& e, Vec2 q, double tolerance, double edge) {
  const Vec2 d = q - e.sensor.position();
  const double r = d.norm();
  if (r >= e.range - tolerance) return false;
  return r < 1e-9 || std::abs(angle_diff(d.angle(), e.sensor.phi)) <= 0.5 * e.fov + edge;
}

/// Some point of the arc of `arc` (its cone at its range) was not seen free by `by`.
bool arc_unseen(const Echo& arc, const Echo& by, double tolerance, double edge) {
  constexpr int kPoints = 9;  // 3.75 deg apart across 30 deg
  for (int k = 0; k < kPoints; ++k) {
    const double a = arc.fov * (static_cast<double>(k) / (kPoints - 1) - 0.5);
    if (!seen_free(by, arc.sensor.position() + rotate({arc.range, 0.0}, arc.sensor.phi + a),
                   tolerance, edge))
      return true;
  }
  return false;
}

}  // namespace

Vec2 Echo::point() const {
  return sensor.position() + rotate({range, 0.0}, sensor.phi);
}

bool view_change_explains(const Echo& before, const Echo& after, double tolerance, double edge) {
  if (before.fov <= 0 || after.fov <= 0) return false;
  if (after.range < before.range - tolerance) return arc_unseen(after, before, tolerance, edge);
  if (after.range > before.range + tolerance) return arc_unseen(before, after, tolerance, edge);
  return false;
}

void ObstacleTracker::observe(Vec2 p, double t, int sensor, Vec2 axis, Vec2 sensor_velocity) {
  // A ray from 1 m behind the point along the axis: no cone, no view change.
  observe_echo(Echo{{p.x - 1000.0 * axis.x, p.y - 1000.0 * axis.y, axis.angle()}, 1000.0, 0.0}, t,
               sensor, sensor_velocity);
}

const Track* ObstacleTracker::observe_echo(const Echo& e, double t, int sensor,
                                           Vec2 sensor_velocity) {
  const Vec2 p = e.point();
  const Vec2 axis = rotate({1.0, 0.0}, e.sensor.phi);
  const double sideways = std::abs(sensor_velocity.dot(Vec2{-axis.y, axis.x}));
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(t)) return nullptr;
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
    fresh.updates = fresh.since_standing = 1;
    fresh.sensor = sensor;
    fresh.sweep = sideways;
    fresh.last = e;
    tracks_.push_back(fresh);
    return nullptr;
  }
  Track& k = *best;
  const double dt = std::max(0.0, t - k.t);
  const Vec2 predicted = k.at(t);
  const Vec2 residual = p - predicted;
  // The range noise of both echoes (1 % + 5 mm each) and the firmware's whole
  // centimetres: a smaller change is left to the filter.
  const double tolerance = 0.01 * (k.last.range + e.range) + 20.0;
  // The range rate since the previous echo (two-point, along the new axis),
  // and whether it goes on the way the track's velocity says: an approach
  // that brings the echo nearer again, at least at the moving speed.
  const double rate = dt >= cfg_.min_dt ? (p - k.p).dot(axis) / dt : NAN;
  const bool confirms =
      std::isfinite(rate) && rate * k.v.dot(axis) > 0 && std::abs(rate) >= cfg_.min_moving_speed;
  const bool view_changed = cfg_.view_change && e.seen_before &&
                            view_change_explains(k.last, e, tolerance, cfg_.view_edge);
  // A track already trusted as moving stays so: a walker's track whose echo
  // jumps as it leaves the cone or passes a corner of the view must not let
  // go of a vehicle it holds (the jump is left to the filter, as before).
  const bool was_moving = is_moving(k);
  const Vec2 prev_point = k.last.point();
  if (k.doubt) {
    // The velocity came from a jump the cone's move could explain: this echo
    // decides. A standing object stays where the jump put it (its "approach"
    // never brings it nearer again); something that moves goes on. Not
    // confirmed: the velocity starts again from the jumped echo.
    k.doubt = false;
    if (!confirms) k.restart = true;
  }
  // The echo came nearer than the track predicted, by more than the noise,
  // twice in a row: it has started to close in faster (a manoeuvre). The
  // filter follows a change of speed only over ~4 readings (a person standing
  // beside the way who steps out at 1.2 m/s read 300 mm/s after one reading
  // and 690 after two, 0.19 m nearer each); the newest two-point rate counts
  // when it is the faster approach. A steady mover's residuals are noise: its
  // velocity stays the filter's (taking the faster of the two every time
  // biased a 300 mm/s trolley's track fast: the vehicle held ~0.5 s longer).
  // Not for a jump the cone's move explains (the view-change rule's).
  const double step = dt >= cfg_.min_dt ? (p - k.last.point()).dot(axis) : 0.0;
  const double surprise = dt >= cfg_.min_dt ? residual.dot(axis) : 0.0;
  const bool closing_twice =
      !view_changed && k.updates >= 2 && surprise < -tolerance && k.last_surprise < -tolerance;
  if ((k.updates == 1 || k.restart) && dt >= cfg_.min_dt) {
    // Two-point start: the first velocity is the difference of the two echoes
    // (the filter from rest would take ~6 readings to reach a walker's speed).
    k.v = (p - k.p) / dt;
    k.p = p;
  } else {
    k.p = predicted + residual * cfg_.alpha;
    k.v = k.v + residual * (cfg_.beta / std::max(dt, cfg_.min_dt));
  }
  k.v = axis * k.v.dot(axis);
  if (closing_twice) k.v = axis * std::min(k.v.dot(axis), step / dt);
  const double speed = k.v.norm();
  if (speed > cfg_.max_speed) k.v = k.v * (cfg_.max_speed / speed);
  k.sweep = std::max(0.8 * k.sweep, sideways);
  k.t = std::max(k.t, t);
  if (dt >= cfg_.min_dt) k.last_surprise = surprise;
  k.last = e;
  k.restart = false;
  ++k.updates;
  ++k.since_standing;
  const int steady = k.steady;
  k.steady =
      std::abs((prev_point - e.sensor.position()).norm() - e.range) <= tolerance ? k.steady + 1 : 0;
  if (e.on_standing && view_changed && steady < 4) {
    // The echo is where something already stood (a point of the layer seen
    // well before, inside this cone at this range) and the cone's own move
    // explains the jump: the cone moved over a standing object. The track
    // starts afresh here; a mover needs min_updates echoes again. Both are
    // needed: a trolley that stood and starts moving has its old surface
    // around it (its near side crosses the old one), and the standing point
    // alone released it (side-diagonal: 5 hits of 13 against 1 of 14).
    k.p = p;
    k.v = {};
    k.since_standing = cfg_.min_updates - 1;
    k.doubt = false;
    k.restart = true;
    k.last_surprise = 0;
    return nullptr;
  }
  if (view_changed && !confirms && !was_moving) {
    // Another part of a standing object may have come into view (or left
    // it): the velocity this jump gave is in doubt until the next echo
    // (moving() leaves the track out meanwhile), and the track stands at the
    // new echo, where the next one starts from if it does not confirm.
    k.p = p;
    k.doubt = true;
  }
  return is_moving(k) ? &k : nullptr;
}

void ObstacleTracker::update(double t) {
  now_ = std::max(now_, t);
  for (Track& k : tracks_) {
    if (!is_moving(k)) continue;
    if (!k.moved || k.v.norm() > k.moving_v.norm()) {
      k.moving_v = k.v;
    } else if (reversed(k)) {
      // A slower reversed reading is no moving state of its own (out_of_view_movers):
      // the last one before it is what is extrapolated, for no longer than lost_memory.
      continue;
    }
    if (!k.moved) k.moving_from = k.p;
    k.moved = true;
    k.moving_p = k.p;
    k.moving_t = k.t;
  }
  auto memory = [&](const Track& k) {
    return travelled(k) ? cfg_.lost_memory : cfg_.brief_lost_memory;
  };
  std::erase_if(lost_, [&](const Track& k) { return t - k.moving_t > memory(k); });
  std::erase_if(tracks_, [&](const Track& k) {
    if (t - k.t <= cfg_.lifetime) return false;
    // Gone unseen after it travelled, or while it still moved (however briefly seen).
    if ((travelled(k) || is_moving(k)) && t - k.moving_t <= memory(k)) {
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
  for (const Track& k : tracks_) {
    const bool reversed_unseen = reversed(k) && now_ - k.t >= cfg_.reversed_unseen;
    if (travelled(k) && (!is_moving(k) || reversed_unseen) && k.t - k.moving_t <= cfg_.lost_memory)
      last_moving_state(k);
  }
  return out;
}

bool ObstacleTracker::travelled(const Track& k) const {
  return k.moved && (k.moving_p - k.moving_from).norm() >= cfg_.lost_min_travel;
}

bool ObstacleTracker::reversed(const Track& k) const {
  // Came on: its fastest velocity against the sensor's axis, and that far along it (the echo's
  // point also slides across the axis with the cone and with a body crossing it).
  const double along = k.moving_v.norm();
  return cfg_.hold_reversed && k.moved && along > 0 && k.v.dot(k.moving_v) < 0 &&
         k.moving_v.dot(rotate({1.0, 0.0}, k.last.sensor.phi)) < 0 &&
         (k.moving_p - k.moving_from).dot(k.moving_v) / along >= cfg_.reversed_min_travel;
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

bool ObstacleTracker::is_moving(const Track& k, double min_speed) const {
  return k.updates >= cfg_.min_updates && k.since_standing >= cfg_.min_updates && !k.doubt &&
         k.v.norm() >= min_speed + k.sweep;
}

std::vector<Track> ObstacleTracker::moving() const {
  std::vector<Track> out;
  for (const Track& k : tracks_)
    if (is_moving(k)) out.push_back(k);
  return out;
}

std::vector<Track> ObstacleTracker::moving_before_a_vehicle_at_rest() const {
  std::vector<Track> out;
  for (const Track& k : tracks_)
    if (is_moving(k, std::min(cfg_.min_moving_speed, cfg_.at_rest_moving_speed))) out.push_back(k);
  return out;
}

}  // namespace mecanum::safety
