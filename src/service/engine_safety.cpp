// The mission engine's obstacle safety (docs/safety.md): the sonars' readings
// into the obstacle layer every tick, the protective and warning fields
// against it, and what follows from them — a controlled stop along the path,
// a slow-down (a replan with a speed cap), a replan around the detected
// obstacles under a deadline, waiting "blocked", resuming once the way
// clears. Kept apart from engine.cpp: the tick calls safety_feed and
// safety_decide, apply_plan reports obstacle plans back.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include <fmt/format.h>

#include "core/angle.hpp"
#include "safety/detected_obstacles.hpp"
#include "service/engine.hpp"

namespace mecanum::service {
namespace {

constexpr std::size_t kMaxStatePoints = 512;

/// The bus index (0x11 -> 0, ... 0x14 -> 3) of a mount, or -1.
int bus_index(std::uint8_t address) {
  return address >= 0x11 && address <= 0x14 ? address - 0x11 : -1;
}

/// The parsed status report's sonars (io) as the safety library's readings.
std::optional<std::array<safety::SonarReading, 4>> sonar_fields(const io::StatusReport& r) {
  if (!r.has_sonar) return std::nullopt;
  std::array<safety::SonarReading, 4> out{};
  for (std::size_t i = 0; i < 4; ++i) {
    using K = safety::SonarReading::Kind;
    const io::SonarReading& s = r.sonar[i];
    out[i].kind = s.kind == io::SonarReading::Kind::kDead     ? K::kDead
                  : s.kind == io::SonarReading::Kind::kNoEcho ? K::kNoEcho
                                                              : K::kRange;
    out[i].range_mm = s.range_mm;
    out[i].age_s = s.age_s;
  }
  return out;
}

/// What a protective stop brakes at: the fields are sized with it.
double protective_brake(const safety::SafetyFieldConfig& f, const Limits& limits) {
  return std::max(limits.a, f.protective_decel);
}

}  // namespace

void MissionEngine::safety_setup() {
  if (scene_.sonars.empty()) {
    event("the scene has no sonars (sonars: []): obstacle protection is off", 0);
    protection_warned_ = true;
    return;
  }
  // Echoes of the scene's own obstacles are explained by them (not detected);
  // the workspace border is no wall.
  auto statics = std::make_shared<const std::vector<Obstacle>>(scene_.obstacles);
  layer_.emplace(scene_.sonars, cfg_.obstacle_layer, [statics](Vec2 p) {
    double d = std::numeric_limits<double>::infinity();
    for (const Obstacle& o : *statics) d = std::min(d, obstacle_distance(o, p));
    return d;
  });
}

void MissionEngine::safety_feed(double t) {
  if (!layer_ || !estimator_.initialised()) return;
  pose_history_.add(t, estimator_.pose_at(t));
  const auto& tel = link_.telemetry();
  if (tel && tel->t > last_sonar_report_t_) {
    last_sonar_report_t_ = tel->t;
    if (const auto fields = sonar_fields(tel->report)) {
      if (!sonar_reports_) event("sonars reporting: obstacle protection is on", t);
      sonar_reports_ = true;
      std::vector<safety::SonarReading> readings;
      for (const SonarMount& m : layer_->mounts()) {
        const int i = bus_index(m.address);
        readings.push_back(i < 0 ? safety::SonarReading{} : (*fields)[static_cast<std::size_t>(i)]);
      }
      layer_->add_report(tel->t - cfg_.link_latency, readings,
                         [this](double tt) { return pose_history_.at(tt); });
    } else if (!sonar_reports_ && !protection_warned_) {
      protection_warned_ = true;
      event("the firmware reports no sonars (before 0.3.0): obstacle protection is off", t);
    }
  }
  layer_->update(t, estimator_.pose_at(t));
  follow_the_sensors(t);
}

void MissionEngine::follow_the_sensors(double t) {
  const std::vector<safety::SonarView>& views = layer_->views();
  unsigned seeing = 0;
  for (std::size_t i = 0; i < views.size() && i < 32; ++i)
    if (views[i].sees()) seeing |= 1u << i;
  // Chosen only when which sensors see changes (a few thousand angle tests), one
  // change at a time, each blended in over change_time.
  const safety::HeadingSweepConfig& hs = cfg_.heading_sweep;
  if (seeing == sweep_seeing_ || t - sweep_schedule_.since < hs.change_time) return;
  // A sensor still to report after start-up has not failed: its first reading comes within
  // a round (one dead from boot counts as failed 1.9 s after the first report). A shape
  // chosen for it held for change_time and blended back as long (the first report often
  // lacks three of four: the heading swung +90 deg for 6 s, and a walker came from the gap
  // it left, holdout two-crossings seeds 37 and 56); the fields hold its direction meanwhile.
  if (std::any_of(views.begin(), views.end(),
                  [](const safety::SonarView& v) { return v.awaited(); }))
    return;
  sweep_seeing_ = seeing;
  const safety::SweepShape now = sweep_schedule_.to.value_or(hs.normal());
  const safety::SweepShape want =
      safety::choose_sweep(hs, views, scene_.limits.omega, scene_.limits.alpha, turn_.to);
  if (want == now) return;
  sweep_schedule_ = {now, want, t};
  std::string blind;
  for (const safety::SonarView& v : views)
    if (!v.sees()) blind += fmt::format("{}0x{:02x}", blind.empty() ? "" : ", ", v.mount.address);
  event(blind.empty() ? std::string("every sonar sees: the heading swings as usual")
        : want == hs.normal()
            ? fmt::format(
                  "sonar {} does not see: the heading swings as usual (the others cover its side)",
                  blind)
            : fmt::format("sonar {} does not see: the heading swings {:+.0f} deg towards it", blind,
                          want.centre * 180.0 / std::numbers::pi),
        t);
}

void MissionEngine::attend(double t) {
  const safety::HeadingSweepConfig& hs = cfg_.heading_sweep;
  std::optional<safety::AttentionTarget> want;
  if (layer_ && sonar_reports_ && ref_ && mode_ == Mode::kMoving && !obstacle_hold_ &&
      t < ref_->end())
    want =
        safety::attention_offset(hs, ref_->at(t), turned(t), layer_->views(), standing_points(t));
  // The same side as the one watched; the other side is a new attention.
  if (want && (!attention_.on || want->side == attention_side_)) attention_seen_t_ = t;
  if (t < attention_.since + hs.attention_blend) return;  // one blend at a time
  if (!attention_.on && want) {
    attention_ = {want->offset, true, t};
    attention_side_ = want->side;
    layer_->watch(static_cast<int>(want->watcher));
  } else if (attention_.on && t - attention_seen_t_ >= hs.attention_hold) {
    attention_ = {attention_.offset, false, t};
    layer_->watch(-1);
  }
}

std::vector<safety::ObstaclePoint> MissionEngine::standing_points(double t) const {
  std::vector<safety::ObstaclePoint> points = layer_->points();
  for (const safety::ObstaclePoint& q : backed_off_from_)
    if (t - q.t <= cfg_.obstacle_layer.point_lifetime) points.push_back(q);
  return points;
}

std::vector<Obstacle> MissionEngine::current_detected(Vec2 vehicle) const {
  if (!layer_) return {};
  std::vector<safety::ObstaclePoint> points = standing_points(last_safety_t_);
  // What stood there and left every cone's view unseen is still there (a box's
  // corner beside the vehicle, in a blind sector): the plan that turns back to
  // it must know it (docs/safety.md "Out of view, not gone").
  if (cfg_.plan_around_unseen)
    for (const safety::ObstaclePoint& q : layer_->unseen())
      if ((q.p - vehicle).norm() <= scene_.vehicle_radius + cfg_.unseen_reach) points.push_back(q);
  // A moving obstacle also blocks where it is going: its track's predicted
  // positions over the next approach_hold_horizon (one point per ~100 mm), so
  // a detour keeps out of its way instead of meeting it (docs/safety.md).
  const double now = std::max(0.0, last_safety_t_);
  for (const safety::Track& k : layer_->tracker().moving()) {
    if (k.v.dot(vehicle - k.at(now)) <= 0) continue;  // moving away: where it is is enough
    const double step = std::clamp(100.0 / k.v.norm(), 0.05, 1.0);
    // The echo is the obstacle's near surface on one axis: its extent across
    // its motion is unknown, counted as a person's or a trolley's half width.
    const Vec2 across = Vec2{-k.v.y, k.v.x} * (cfg_.track_half_width / k.v.norm());
    for (double tau = 0; tau <= cfg_.approach_hold_horizon; tau += step)
      for (double side : {-1.0, 0.0, 1.0}) points.push_back({k.at(now + tau) + across * side, now});
  }
  safety::DetectedObstacleConfig dc = cfg_.detected;
  dc.point_radius = detected_point_radius();
  // The planner's inflation: the vehicle must be free where it stands (a
  // protective stop keeps it the fields' lateral margin away from points).
  return safety::detected_obstacles(points, vehicle,
                                    scene_.vehicle_radius + scene_.safety_margin + 1.0, dc);
}

double MissionEngine::detected_point_radius() const {
  // A sensor that failed (not one still to report after start-up): the turned cones'
  // arcs are wide already (DetectedObstacleConfig::degraded_point_radius).
  return a_sensor_has_failed() ? cfg_.detected.degraded_point_radius : cfg_.detected.point_radius;
}

bool MissionEngine::a_sensor_has_failed() const {
  return layer_ && std::any_of(layer_->views().begin(), layer_->views().end(),
                               [](const safety::SonarView& v) { return v.failed(); });
}

std::vector<safety::Track> MissionEngine::out_of_view_bodies() const {
  std::vector<safety::Track> out;
  if (!layer_) return out;
  for (const safety::Track& k : layer_->tracker().out_of_view_movers()) {
    const double speed = k.v.norm();
    if (speed <= 0) continue;
    // The echo was its near surface: the body reaches up to a person's or a
    // trolley's width behind it, against its motion.
    safety::Track back = k;
    back.p = k.p - k.v * (2.0 * cfg_.track_half_width / speed);
    out.push_back(k);
    out.push_back(back);
    // The fastest velocity seen may be too fast (noise, a range jump): the far
    // side at a share of it too, so that a slower body has passed as well.
    if (cfg_.out_of_view_slow_share > 0) {
      back.v = back.v * cfg_.out_of_view_slow_share;
      out.push_back(back);
    }
  }
  return out;
}

void MissionEngine::swap_world(std::vector<Obstacle> detected) {
  auto w = std::make_shared<const PlanWorld>(scene_, *world_->virtual_obstacles, detected,
                                             cfg_.planner, plan_wheels());
  std::lock_guard lock(world_mutex_);
  world_ = std::move(w);
}

void MissionEngine::safety_decide(double t) {
  const double dt = last_safety_t_ < 0 ? 0.0 : std::clamp(t - last_safety_t_, 0.0, 0.1);
  last_safety_t_ = t;
  if (!layer_ || !sonar_reports_ || mode_ != Mode::kMoving || !ref_) {
    assessment_ = {};
    if (!obstacle_hold_) safety_mode_ = SafetyMode::kClear;
    return;
  }
  if (obstacle_hold_) {
    if (t >= ref_->end()) {
      safety_info_.blocked_s += dt;
      if (mission_) mission_->blocked_s += dt;
    }
    last_held_t_ = t;
    safety_at_rest(t);
    return;
  }
  const TrajectoryState r = ref_->at(t);
  const safety::FieldInput in{estimator_.pose_at(t), r.velocity.linear(),
                              scene_.vehicle_radius, protective_brake(cfg_.fields, scene_.limits),
                              scene_.limits.v,       t};
  const std::vector<safety::Track> moving = layer_->tracker().moving();
  assessment_ =
      safety::assess(cfg_.fields, in, layer_->points(), layer_->views(), moving,
                     layer_->new_objects(cfg_.known_object_age, cfg_.known_object_distance));
  if (after_stop_ != After::kNothing) return;  // already braking to plan from rest
  using V = safety::SafetyAssessment::Verdict;
  // Something moving comes at the vehicle and will pass close by soon: stop
  // and let it pass (at rest it holds the vehicle, safety_at_rest) rather
  // than drive on beside it, out of the swinging cones' view.
  if (const safety::Track* k = safety::approaching(
          moving, in.pose.position(), t, scene_.vehicle_radius + cfg_.approach_hold_distance,
          cfg_.approach_stop_horizon)) {
    safety_hold(t, fmt::format("obstacle approaching at {:.0f} mm/s", k->v.norm()));
    return;
  }
  // Something detected lies on the rest of the path, or comes at the vehicle
  // and its way (the next approach_hold_horizon) crosses it: around it now,
  // from the moving state, while there is time (the fields only act within
  // the stopping distance).
  if (assessment_.verdict != V::kStop && t >= next_slow_t_ && plan_ticket_ == 0 &&
      (!layer_->points().empty() || (cfg_.plan_around_unseen && !layer_->unseen().empty()) ||
       safety::approaching(moving, r.pose.position(), t,
                           scene_.vehicle_radius + cfg_.approach_hold_distance,
                           2.0 * cfg_.approach_hold_horizon))) {
    Scene detected_only = scene_;
    detected_only.obstacles = current_detected(r.pose.position());
    const ConfigurationSpace space(detected_only, -0.5 * scene_.safety_margin);
    if (!detected_only.obstacles.empty() &&
        !remaining_collision(ref_->traj, r.path_position, space).empty()) {
      next_slow_t_ = t + cfg_.slow_replan_period;
      requested_cap_ = speed_cap_;
      replan_around_obstacles(t, true);
      detour_optional_ = true;
      return;
    }
  }
  if (assessment_.verdict == V::kStop) {
    safety_hold(t, assessment_.reason, assessment_.new_object);
    return;
  }
  if (assessment_.verdict == V::kSlow) {
    safety_mode_ = SafetyMode::kSlow;
    safety_reason_ = assessment_.reason;
    if (t < next_slow_t_ || plan_ticket_ != 0) return;
    next_slow_t_ = t + cfg_.slow_replan_period;
    const double cap = std::max(2.0 * cfg_.fields.min_speed, assessment_.speed_limit);
    ++safety_info_.slowdowns;
    // Something of the layer lies on the rest of the path: around it at once
    // (from the moving state); else only slower.
    Scene detected_only = scene_;
    detected_only.obstacles = current_detected(r.pose.position());
    const ConfigurationSpace space(detected_only, -0.5 * scene_.safety_margin);
    if (!detected_only.obstacles.empty() &&
        !remaining_collision(ref_->traj, r.path_position, space).empty()) {
      requested_cap_ = cap;
      replan_around_obstacles(t, true);
      return;
    }
    event(fmt::format("mission {}: slowing to {:.0f} mm/s: {}", mission_->id, cap,
                      assessment_.reason),
          t);
    const double th = t + cfg_.handover;
    obstacle_plan_ = false;
    request_plan(t, ref_->at(th), th, cap);
    return;
  }
  safety_mode_ = SafetyMode::kClear;
  safety_reason_.clear();
  // Cleared again: back to the speed the way allows (probed at the scene's limit).
  if (speed_cap_ > 0 && t >= next_slow_t_ && plan_ticket_ == 0 && r.velocity.linear().norm() > 1) {
    safety::FieldInput probe = in;
    probe.velocity = r.velocity.linear() * (scene_.limits.v / r.velocity.linear().norm());
    const auto p = safety::assess(cfg_.fields, probe, layer_->points(), layer_->views(), moving);
    // Hysteresis: up only well above the cap, and to a little below the
    // limit, so that the next tick's field does not slow down again at once.
    if (p.speed_limit > 1.3 * speed_cap_) {
      next_slow_t_ = t + cfg_.slow_replan_period;
      const double cap = p.speed_limit >= scene_.limits.v ? 0.0 : 0.95 * p.speed_limit;
      event(cap > 0 ? fmt::format("mission {}: speed up to {:.0f} mm/s", mission_->id, cap)
                    : fmt::format("mission {}: the way is clear: full speed", mission_->id),
            t);
      const double th = t + cfg_.handover;
      obstacle_plan_ = false;
      request_plan(t, ref_->at(th), th, cap);
    }
  }
}

void MissionEngine::safety_hold(double t, const std::string& why, bool new_object) {
  safety_mode_ = SafetyMode::kProtectiveStop;
  safety_reason_ = why;
  if (obstacle_hold_) return;
  // Every stop from motion counts: the fields' and a failed replan's.
  ++safety_info_.protective_stops;
  event(fmt::format("mission {}: protective stop: {}", mission_->id, why), t);
  if (!paused_) paused_ = ref_;  // what resume continues along once the way is clear
  stop_along_path(t, protective_brake(cfg_.fields, scene_.limits));
  plan_ticket_ = 0;
  outcome_.reset();
  obstacle_plan_ = false;
  obstacle_hold_ = true;
  hold_since_ = t;
  looked_this_hold_ = false;
  hold_for_a_new_object_ = new_object;
  if (new_object) new_object_stop_t_ = t;
  // Held while docking: docking starts afresh (and its timeout with it) once the way is
  // clear; the hold's own bound is the blocked timeout (was: not_settled after a hold
  // for a false "approaching" track of a box the turning cones swept across).
  docking_.reset();
  // Stuck since the first stop without progress, as long as the stops come within twice
  // the blocked timeout of the last hold (wandering along an unseen wall drove 35 s between
  // holds against a timeout of 30; a longer free drive is a new blockage). Progress is a
  // stop progress_distance nearer the
  // mission's next target (its next via point, else the goal) than that first one, or a
  // via point passed. Detours along a wall seen one arc at a time, up and down it, are no
  // progress however far they go (a wall across the whole hall: blocked after 141 s of
  // them instead of the timeout's 30 when distance driven counted).
  const Vec2 here = estimator_.pose_at(t).position();
  const std::size_t via = mission_ ? mission_->via_passed : 0;
  const double togo = !mission_                    ? 0.0
                      : via < mission_->via.size() ? (here - mission_->via[via]).norm()
                                                   : (here - mission_->goal.position()).norm();
  if (stuck_since_ < 0 || t - last_held_t_ > 2.0 * cfg_.blocked_timeout || via != stuck_via_ ||
      stuck_togo_ - togo > cfg_.progress_distance) {
    stuck_since_ = t;
    stuck_togo_ = togo;
    stuck_via_ = via;
  }
  last_held_t_ = t;
  next_obstacle_try_t_ = t + cfg_.obstacle_retry_period;
}

void MissionEngine::safety_at_rest(double t) {
  if (t < ref_->end()) return;  // still braking
  if (cfg_.blocked_timeout > 0 && t - stuck_since_ > cfg_.blocked_timeout) {
    safety_mode_ = SafetyMode::kBlocked;
    const std::string why = safety_reason_;
    end_mission(MissionStatus::kFailed,
                fmt::format("failed: blocked: {} for {:.0f} s", why, cfg_.blocked_timeout), t);
    safety_reason_ = why;
    mode_ = Mode::kIdle;
    ref_.reset();
    paused_.reset();
    return;
  }
  if (plan_ticket_ != 0 || t < next_obstacle_try_t_) return;
  next_obstacle_try_t_ = t + cfg_.obstacle_retry_period;
  const Pose2 here = ref_->at(t).pose;
  const std::vector<safety::Track> moving = layer_->tracker().moving();
  // Something keeps coming at the stopped vehicle: any motion now could meet
  // it while moving; wait at rest until it has passed or turned away (it may
  // pass a vehicle at rest; docs/safety.md "Closing speed"). At rest a slower
  // range rate counts already (nothing of the vehicle's own moves the view). The
  // tracks are kept while `k` points into them.
  const std::vector<safety::Track> closing = layer_->tracker().moving_before_a_vehicle_at_rest();
  if (const safety::Track* k = safety::approaching(
          closing, here.position(), t, scene_.vehicle_radius + cfg_.approach_hold_distance,
          cfg_.approach_hold_horizon)) {
    safety_mode_ = SafetyMode::kProtectiveStop;
    safety_reason_ = fmt::format("obstacle approaching at {:.0f} mm/s", k->v.norm());
    hold_since_ = t;
    return;
  }
  // A moving obstacle out of view (too close for any cone: within a sensor's
  // minimum range, over or beside the vehicle, in a blind sector), or whose
  // echo stopped closing in (its edge in a cone while the body comes on), is
  // still there: its last moving state extrapolated, near surface and far
  // side, holds the vehicle like a track.
  const std::vector<safety::Track> lost = out_of_view_bodies();
  if (const safety::Track* k = safety::approaching(
          lost, here.position(), t, scene_.vehicle_radius + cfg_.approach_hold_distance,
          cfg_.approach_hold_horizon)) {
    safety_mode_ = SafetyMode::kProtectiveStop;
    safety_reason_ =
        fmt::format("obstacle out of view, last seen moving at {:.0f} mm/s", k->v.norm());
    hold_since_ = t;
    return;
  }
  // Something touches the vehicle at rest (an obstacle passing over it): no
  // plan can leave through it; wait until it has gone. What stays that long
  // stands against the vehicle: away from it (back_off: only where nothing moves
  // near, into a direction a sonar sees free).
  const auto& pts = layer_->points();
  if (std::any_of(pts.begin(), pts.end(), [&](const safety::ObstaclePoint& q) {
        return (q.p - here.position()).norm() < scene_.vehicle_radius + cfg_.touch_distance;
      })) {
    if (touch_since_ < 0) touch_since_ = t;
    if (t - touch_since_ >= cfg_.touch_wait && back_off(t, here, moving)) {
      touch_since_ = -1;
      return;
    }
    safety_mode_ = SafetyMode::kProtectiveStop;
    safety_reason_ = "an obstacle touches the vehicle";
    hold_since_ = t;
    return;
  }
  touch_since_ = -1;
  // The last plan from here was one the field would stop (too near to what
  // was detected): away from it first, where a sonar sees the way free.
  if (field_refused_ && back_off(t, here, moving)) return;
  // 1. The interrupted path is clear again (the person walked on): resume it. Not before
  // the new-object delay after a stop for a newly seen object (from that stop: holds at rest
  // since have their own reasons): a walker stepping towards the way walks on in a blind
  // sector of the cones at rest, not gone.
  const bool new_object_wait = hold_for_a_new_object_ && cfg_.resume_after_new_object_delay &&
                               t - new_object_stop_t_ < cfg_.new_object_replan_delay;
  if (paused_) {
    const Path& path = paused_->traj.path();
    const double s = ref_->at(t).path_position;
    const Vec2 ahead = path.point_at(std::min(path.length(), s + 20.0)) - path.point_at(s);
    bool clear = false, sensor_failed = false;
    std::string why;
    if (ahead.norm() > 1e-6) {
      const safety::FieldInput probe{
          estimator_.pose_at(t), ahead * (scene_.limits.v / ahead.norm()),
          scene_.vehicle_radius, protective_brake(cfg_.fields, scene_.limits),
          scene_.limits.v,       t};
      const auto p = safety::assess(cfg_.fields, probe, layer_->points(), layer_->views(), moving);
      why = p.reason;
      sensor_failed = p.sensor_failed;
      Scene detected_only = scene_;
      detected_only.obstacles = current_detected(here.position());
      const ConfigurationSpace space(detected_only, -0.5 * scene_.safety_margin);
      clear =
          p.verdict != safety::SafetyAssessment::Verdict::kStop &&
          (detected_only.obstacles.empty() || remaining_collision(paused_->traj, s, space).empty());
    } else {
      clear = true;  // at the end of the path: only the final turn is left
    }
    if (clear && !new_object_wait && look_along(t, here, ahead)) return;
    if (clear && !new_object_wait) {
      // Planned afresh from rest at full speed (the interrupted trajectory
      // may carry a slow-down's cap); an obstacle plan: failing it is "blocked".
      event(fmt::format("mission {}: the way is clear again: resuming", mission_->id), t);
      safety_mode_ = SafetyMode::kClear;
      safety_reason_.clear();
      TrajectoryState at_rest;
      at_rest.pose = here;
      swap_world(current_detected(here.position()));
      request_plan(t, at_rest, -1, 0, cfg_.obstacle_plan_time);
      obstacle_plan_ = true;
      return;
    }
    if (!why.empty()) safety_reason_ = why;
    // A sensor that does not see blocks its direction (fail safe): the
    // interrupted path cannot go on, but a plan from rest may leave another
    // way (one that needs the blind direction is not taken: apply_plan).
    if (sensor_failed) safety_mode_ = SafetyMode::kBlocked;
    // A sensor does not come back by waiting for it like a person walking past: a
    // plan from rest at once (it may turn the heading, turn_towards_a_seeing_sonar).
    if (sensor_failed) {
      replan_around_obstacles(t, false);
      return;
    }
  }
  // 2. It stays in the way: around it, from rest. Longer after a stop for a newly
  // seen object: a person crossing is gone in a moment, and a detour started meanwhile
  // goes where they walk.
  const double delay =
      hold_for_a_new_object_ ? cfg_.new_object_replan_delay : cfg_.obstacle_replan_delay;
  if (t - hold_since_ >= delay) replan_around_obstacles(t, false);
}

bool MissionEngine::look_along(double t, const Pose2& here, Vec2 way) {
  if (look_from_ && t < turn_.end() + cfg_.turn_lead) return true;  // the look settles
  // Once per hold: turned back, the way is blind again, and it was seen.
  if (!cfg_.look_before_resuming || looked_this_hold_ || !(way.norm() > 1e-9)) return false;
  const std::vector<safety::SonarView>& views = layer_->views();
  const double alpha = wrap_angle(way.angle() - estimator_.pose_at(t).phi);  // vehicle frame
  const safety::SonarView* best = nullptr;
  for (const safety::SonarView& v : views) {
    if (!v.sees()) continue;
    if (std::abs(angle_diff(alpha, v.mount.mount.phi)) <= 0.5 * v.mount.fov) return false;  // seen
    if (!best || std::abs(angle_diff(alpha, v.mount.mount.phi)) <
                     std::abs(angle_diff(alpha, best->mount.mount.phi)))
      best = &v;
  }
  if (!best) return false;
  const double delta = angle_diff(alpha, best->mount.mount.phi);
  if (std::abs(delta) > cfg_.look_max_turn) return false;
  // Only with something detected in the corridor the way starts along (within look_reach of
  // the outline): in the open a blind start meets what the cones see coming.
  const Vec2 u = way / way.norm();
  auto near = [&](const safety::ObstaclePoint& q) {
    const Vec2 d = q.p - here.position();
    const double along = d.dot(u);
    return along >= 0 && along <= scene_.vehicle_radius + cfg_.look_reach &&
           std::abs(d.cross(u)) <= scene_.vehicle_radius + scene_.safety_margin;
  };
  const std::vector<safety::ObstaclePoint> points = standing_points(t);
  if (std::none_of(points.begin(), points.end(), near) &&
      std::none_of(layer_->unseen().begin(), layer_->unseen().end(), near))
    return false;
  // The heading turns by delta: the way then lies on that cone's axis. Back once the way is
  // decided (look_back, as the next plan is requested): the swing covers the gaps when
  // moving, and looks added up.
  if (!look_from_) look_from_ = turned(t);
  looked_this_hold_ = true;
  turn_ = turn_from_now(turned(t) + delta, t);
  sweep_seeing_ = ~0u;  // the swing's shape is chosen again for the turned cones
  next_obstacle_try_t_ = turn_.end() + cfg_.turn_lead;
  event(fmt::format("mission {}: the way on starts where no sonar looks: the heading turns {:+.0f} "
                    "deg at rest to look first",
                    mission_->id, delta * 180.0 / std::numbers::pi),
        t);
  return true;
}

void MissionEngine::look_back(double t) {
  if (!look_from_) return;
  turn_ = turn_from_now(*look_from_, t);
  look_from_.reset();
}

std::string MissionEngine::needs_a_blind_sonar(const Trajectory& traj, double t0,
                                               const safety::HeadingTurn& turn, double from_tau,
                                               double horizon) const {
  if (!layer_ || !sonar_reports_) return {};
  const std::vector<safety::SonarView>& views = layer_->views();
  // Every 0.1 s (20 mm at 200 mm/s): bounded, a few hundred samples at most per plan.
  from_tau = std::clamp(from_tau, 0.0, traj.duration());
  const double span = std::min(traj.duration() - from_tau, std::max(0.0, horizon));
  const int n = std::max(1, static_cast<int>(std::ceil(span / 0.1)));
  for (int k = 0; k <= n; ++k) {
    const double tau = from_tau + span * k / n;
    const TrajectoryState r = swung(traj.at(tau), t0 + tau, turn);
    const Vec2 v = r.velocity.linear();
    if (v.norm() < cfg_.fields.min_speed) continue;
    const safety::SonarView* s =
        safety::responsible_sonar(views, wrap_angle(v.angle() - r.pose.phi));
    if (s && !s->sees())
      return fmt::format(
          "sonar 0x{:02x} {} (fail safe): the way at ({:.0f}, {:.0f}) goes where it looks",
          s->mount.address, safety::sonar_status_name(s->status), r.pose.x, r.pose.y);
  }
  return {};
}

void MissionEngine::turn_towards_a_seeing_sonar(const Trajectory& traj, double t, double& start) {
  const safety::HeadingSweepConfig& hs = cfg_.heading_sweep;
  if (!layer_ || !sonar_reports_ || !hs.enabled || !hs.follow_dead_sensors) return;
  // Only for a sensor that failed: one not heard from yet (a mission right after start-up)
  // is expected within a cycle, and the fields hold the vehicle until it is.
  if (!a_sensor_has_failed()) return;
  start = std::max(start, turn_.end());  // a turn under way: the plan starts once it settled
  const std::string blind = needs_a_blind_sonar(traj, start, turn_);
  if (blind.empty()) return;
  // Turned by pi the rear sensor looks where the front one did (and the sides stay
  // sides: the swing covers the gaps as usual); else a side one. The turn happens at
  // rest, so the mission's path and its final heading stay as planned.
  const double now = turned(t);
  for (const double to : {std::numbers::pi, 0.5 * std::numbers::pi, -0.5 * std::numbers::pi, 0.0}) {
    if (std::abs(angle_diff(to, now)) < 1e-9) continue;
    const safety::HeadingTurn turn = turn_from_now(to, t);
    const double T = turn.duration();
    // The plan may start while the heading still turns, once the way it drives is
    // seen all along (driving forward with the front one dead: a third of the turn),
    // and turn_lead later: the vehicle's heading lags the reference's (the tick's field
    // judges the way by the estimated heading).
    // Searched over the turn and a second after it (bounded: this runs in the tick), the
    // whole way checked once for the start found.
    double t0 = -1;
    for (int k = 0; k <= 30 && t0 < 0; ++k)
      if (needs_a_blind_sonar(traj, t + T * k / 30, turn, 0.0, T + 1.0).empty())
        t0 = t + T * k / 30;
    if (t0 < 0) continue;
    const double begin = std::min(t0 + cfg_.turn_lead, t + T);
    if (!needs_a_blind_sonar(traj, begin, turn).empty()) continue;
    turn_ = turn;
    start = begin;
    sweep_seeing_ = ~0u;  // the swing's shape is chosen again for the turned cones
    event(fmt::format("mission {}: {}: the heading turns {:+.0f} deg at rest first, so that "
                      "a sonar that sees looks where the vehicle goes",
                      mission_->id, blind.substr(0, blind.find(':')),
                      angle_diff(to, now) * 180.0 / std::numbers::pi),
          t);
    return;
  }
}

void MissionEngine::turn_back_before_the_goal(double t) {
  if (std::abs(angle_diff(turn_.to, 0.0)) < 1e-9 || t < turn_.end() || !ref_ || !mission_ ||
      t >= ref_->end() || (ref_->traj.goal().position() - mission_->goal.position()).norm() > 1.0)
    return;
  const safety::HeadingTurn back = turn_back(t);
  if (t + back.duration() < ref_->end()) return;
  // With a margin for the vehicle's lag behind its reference at the end of the way:
  // checked as if the turn were turn_lead further on.
  safety::HeadingTurn ahead = back;
  ahead.since -= cfg_.turn_lead;
  if (!needs_a_blind_sonar(ref_->traj, ref_->t0, ahead, t - ref_->t0).empty()) return;
  turn_ = back;
  event(fmt::format("mission {}: near the goal: the heading turns back {:+.0f} deg", mission_->id,
                    (back.to - back.from) * 180.0 / std::numbers::pi),
        t);
}

std::string MissionEngine::stopped_by_the_field(const Trajectory& traj, double t0,
                                                const safety::HeadingTurn& turn) const {
  if (!layer_ || !sonar_reports_) return {};
  const std::vector<safety::ObstaclePoint> points = standing_points(t0);
  if (points.empty()) return {};
  const double horizon = std::min(traj.duration(), cfg_.field_check_horizon);
  // Every 0.1 s (20 mm at 200 mm/s), like the tick's field: at most a few dozen assessments.
  const int n = std::max(1, static_cast<int>(std::ceil(horizon / 0.1)));
  for (int k = 0; k <= n; ++k) {
    const double tau = horizon * k / n;
    const TrajectoryState r = swung(traj.at(tau), t0 + tau, turn);
    const safety::FieldInput in{r.pose,
                                r.velocity.linear(),
                                scene_.vehicle_radius,
                                protective_brake(cfg_.fields, scene_.limits),
                                scene_.limits.v,
                                t0 + tau};
    const auto a = safety::assess(cfg_.fields, in, points, layer_->views());
    // A sensor that does not see is needs_a_blind_sonar's: here only the points.
    if (a.verdict == safety::SafetyAssessment::Verdict::kStop && !a.sensor_failed)
      return fmt::format("the protective field would stop it at ({:.0f}, {:.0f}): {}", r.pose.x,
                         r.pose.y, a.reason);
  }
  return {};
}

bool MissionEngine::back_off(double t, const Pose2& here,
                             const std::vector<safety::Track>& moving) {
  const std::vector<safety::ObstaclePoint>& pts = layer_->points();
  // Only from what stands: near something that moves (or moved past the
  // vehicle lately: its track lives on) the hold waits for it instead.
  for (const safety::Track& k : moving)
    if ((k.at(t) - here.position()).norm() < cfg_.back_off_track_distance) return false;
  // A plan leaves a point with the planner's clearance of a detected point
  // (the radius, the scene's margin, the point radius): nearer, the circles
  // are shrunk for the start and the plan may pass inside the field's width.
  const double leave =
      scene_.vehicle_radius + scene_.safety_margin + detected_point_radius() + 20.0;
  auto nearest = [&](Vec2 p) {
    double d = std::numeric_limits<double>::infinity();
    for (const safety::ObstaclePoint& q : pts) d = std::min(d, (q.p - p).norm());
    return d;
  };
  const Vec2 c = here.position();
  const double d0 = nearest(c);
  const Pose2 facing{c.x, c.y, here.phi + turned(t)};  // the heading's turn included
  field_refused_ = false;
  // Away from the near points (each weighted by how far inside it is).
  Vec2 away{};
  for (const safety::ObstaclePoint& q : pts) {
    const Vec2 d = c - q.p;
    const double dn = d.norm();
    if (dn > 1e-6 && dn < leave + 100.0) away += d * ((leave + 100.0 - dn) / dn);
  }
  if (away.norm() < 1e-6) return false;
  Scene statics = scene_;
  statics.obstacles.insert(statics.obstacles.end(), world_->virtual_obstacles->begin(),
                           world_->virtual_obstacles->end());
  const ConfigurationSpace space(statics, -0.5 * scene_.safety_margin);
  const double a_brake = protective_brake(cfg_.fields, scene_.limits);
  const double v = std::min(scene_.limits.v, cfg_.back_off_speed);
  for (double turn : {0.0, 0.5, -0.5, 1.0, -1.0}) {
    const Vec2 u = rotate(away / away.norm(), turn);
    // The shortest move that gets as far from every point as a plan needs.
    double d = 0;
    for (double s = 25.0; s <= cfg_.back_off_max; s += 25.0)
      if (nearest(c + u * s) >= leave) {
        d = s;
        break;
      }
    if (d <= 0) continue;
    const safety::SonarView* sonar =
        safety::responsible_sonar(layer_->views(), wrap_angle(u.angle() - facing.phi));
    if (!sonar || !sonar->sees()) continue;
    const safety::FieldInput probe{facing,  u * v,           scene_.vehicle_radius,
                                   a_brake, scene_.limits.v, t};
    const auto p = safety::assess(cfg_.fields, probe, pts, layer_->views());
    if (p.verdict == safety::SafetyAssessment::Verdict::kStop ||
        p.free_distance < d + cfg_.fields.margin)
      continue;
    bool free = true;
    for (double s = 0; s <= d && free; s += 10.0) free = space.point_free(c + u * s);
    if (!free) continue;
    TrajectoryRequest req;
    req.from = here;
    req.to = Pose2{c.x + u.x * d, c.y + u.y * d, here.phi};
    req.limits = scene_.limits;
    req.limits.v = v;
    auto traj = plan_trajectory(req);
    if (!traj) continue;
    event(fmt::format("mission {}: backing off {:.0f} mm from a detected obstacle {:.0f} mm "
                      "away (sonar 0x{:02x} sees the way free)",
                      mission_->id, d, std::max(0.0, d0 - scene_.vehicle_radius),
                      sonar->mount.address),
          t);
    ref_ = ActiveReference{std::move(*traj), t};
    // Remembered as if seen when the back-off ends: the plan from there
    // still knows them; a cart that left is forgotten as the layer would.
    std::erase_if(backed_off_from_, [&](const safety::ObstaclePoint& q) {
      return t - q.t > cfg_.obstacle_layer.point_lifetime;
    });
    backed_off_from_.insert(backed_off_from_.end(), pts.begin(), pts.end());
    for (safety::ObstaclePoint& q : backed_off_from_) q.t = ref_->end();
    trajectory_samples_.clear();
    paused_.reset();  // a plan from rest follows where the back-off ends
    return true;
  }
  return false;
}

void MissionEngine::replan_around_obstacles(double t, bool moving) {
  late_plans_ = 0;
  detour_optional_ = false;
  if (moving) {
    const double th = t + cfg_.handover;
    const TrajectoryState from = ref_->at(th);
    swap_world(current_detected(from.pose.position()));
    request_plan(t, from, th, requested_cap_, cfg_.obstacle_plan_time);
  } else {
    const Pose2 here = ref_->traj.at(ref_->traj.duration()).pose;
    swap_world(current_detected(here.position()));
    TrajectoryState at_rest;
    at_rest.pose = here;
    request_plan(t, at_rest, -1, 0, cfg_.obstacle_plan_time);
  }
  obstacle_plan_ = true;
  ++safety_info_.replans;
  ++mission_->replans;
  event(fmt::format("mission {}: replanning around {} detected obstacles{}", mission_->id,
                    world_->detected.size(), moving ? " (moving)" : ""),
        t);
}

void MissionEngine::obstacle_plan_failed(double t, const std::string& why) {
  obstacle_plan_ = false;
  if (detour_optional_ && !obstacle_hold_ && ref_) {
    // No way around yet, but the way ahead is still free: drive on, the
    // fields stop the vehicle before the obstacle (and the wait begins there).
    detour_optional_ = false;
    return;
  }
  if (!obstacle_hold_ && ref_) safety_hold(t, why);
  if (safety_mode_ != SafetyMode::kBlocked)
    event(fmt::format("mission {}: blocked: no way around: {}", mission_->id, why), t);
  safety_mode_ = SafetyMode::kBlocked;
  safety_reason_ = "no way around the obstacle: " + why;
  next_obstacle_try_t_ = t + cfg_.obstacle_retry_period;
}

void MissionEngine::obstacle_plan_applied() {
  backed_off_from_.clear();
  obstacle_plan_ = false;
  detour_optional_ = false;
  obstacle_hold_ = false;
  speed_cap_ = requested_cap_;
  if (safety_mode_ != SafetyMode::kSlow) {
    safety_mode_ = SafetyMode::kClear;
    safety_reason_.clear();
  }
}

void MissionEngine::publish_safety(double t) {
  (void)t;
  SafetyInfo& s = safety_info_;
  s.protection = layer_.has_value() && sonar_reports_;
  s.mode = s.protection ? safety_mode_ : SafetyMode::kClear;
  s.reason = s.protection ? safety_reason_ : std::string{};
  s.speed_limit = std::min(scene_.limits.v, assessment_.speed_limit);
  s.protective = assessment_.protective;
  s.warning = assessment_.warning;
  s.sonars.clear();
  s.detected.clear();
  if (!layer_) return;
  for (const safety::SonarView& v : layer_->views()) {
    SonarState o;
    o.address = v.mount.address;
    o.pose = v.pose;
    o.fov = v.mount.fov;
    o.range_min = v.mount.range_min;
    o.range_max = v.mount.range_max;
    o.range = v.range;
    o.status = safety::sonar_status_name(v.status);
    o.age_ms = 1e3 * v.age_s;
    s.sonars.push_back(o);
  }
  const auto& pts = layer_->points();
  const std::size_t from = pts.size() > kMaxStatePoints ? pts.size() - kMaxStatePoints : 0;
  for (std::size_t i = from; i < pts.size(); ++i) s.detected.push_back(pts[i].p);
}

void MissionEngine::record_safety() {
  const SafetyInfo& s = safety_info_;
  record_.safety = s.mode;
  for (std::size_t i = 0; i < record_.sonar_range.size(); ++i)
    record_.sonar_range[i] = i < s.sonars.size() && s.sonars[i].range ? *s.sonars[i].range : NAN;
  record_.protective_stops = s.protective_stops;
  record_.slowdowns = s.slowdowns;
  record_.obstacle_replans = s.replans;
  record_.blocked_s = s.blocked_s;
}

}  // namespace mecanum::service
