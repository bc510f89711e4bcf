#include "service/engine.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "core/angle.hpp"
#include "core/frames.hpp"
#include "service/mission_planner.hpp"

namespace mecanum::service {
namespace {

constexpr std::size_t kMaxEvents = 50;
constexpr std::size_t kMaxVia = 32;
constexpr std::size_t kStateEvents = 20;

bool finite(const Pose2& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.phi);
}

TrajectoryState rest_state(const Pose2& p) {
  TrajectoryState s;
  s.pose = p;
  return s;
}

}  // namespace

MissionEngine::MissionEngine(const Scene& scene, const EngineConfig& cfg, bool inline_planning)
    : scene_(scene), cfg_(cfg), estimator_(cfg.estimator), link_(cfg.link) {
  controller_ = make_controller(
      cfg.controller, {cfg.gains, cfg.feedforward_lead, cfg.ki, cfg.integral_limit, cfg.turn_lag},
      cfg.thesis);
  if (!controller_)
    controller_ = make_controller(
        "ours", {cfg.gains, cfg.feedforward_lead, cfg.ki, cfg.integral_limit, cfg.turn_lag},
        cfg.thesis);
  if (!controller_->docks()) {
    // The thesis' trajectories: trapezoidal profiles (no jerk limit) and a
    // stop at every via point (no blending), within the same limits.
    scene_.blend_radius = 0.0;
    scene_.limits.jerk = 0.0;
    // Nor does the thesis' loop follow a swinging heading (docs/safety.md).
    cfg_.heading_sweep.enabled = false;
  }
  world_ = std::make_shared<const PlanWorld>(scene_, std::vector<Obstacle>{},
                                             std::vector<Obstacle>{}, cfg.planner, plan_wheels());
  safety_setup();
  // Each job plans in the world it finds when it starts: a later change of
  // the virtual obstacles swaps in a new one and asks again (never mutates).
  PlanFunction f = [this](const PlanJob& job, const TerminationCondition& stop) {
    return plan_world()->planner(job, stop);
  };
  if (inline_planning)
    exec_ = std::make_unique<InlineExecutor>(std::move(f));
  else
    exec_ = std::make_unique<ThreadExecutor>(std::move(f));
}

// ---------------------------------------------------------------- the tick

std::string MissionEngine::tick(const TickInput& in) {
  const double t = in.t;
  std::string out = std::move(pending_out_);
  pending_out_.clear();
  link_.receive(in.link_bytes, t);
  link_connected_ = in.link_connected;
  for (const io::LinkEvent& e : link_.take_events())
    if (e.kind == io::LinkEventKind::kReply && e.reply && e.reply->kind == io::ReplyKind::kMessage)
      event("firmware: " + e.reply->text, t);  // the operator sees what the vehicle says
  // The wheels' odometry bridges tracker gaps and tells reflections from
  // real motion; the firmware reports it on request ('?', 10 times a second).
  if (const auto& tel = link_.telemetry(); tel && tel->t > last_odometry_t_) {
    last_odometry_t_ = tel->t;
    estimator_.odometry(tel->t - cfg_.link_latency, tel->report.odometry);
    docking_odometry(tel->t - cfg_.link_latency, tel->report);
  }
  if (!in.link_connected) link_.report_disconnected("the serial port is not open", t);
  tracker_input(in);
  safety_feed(t);

  if (!ready_) {
    if (start_t_ < 0) {
      start_t_ = t;
      if (!cfg_.link.legacy) out += link_.query_version(t);
      next_version_query_t_ = t + 1.0;
    }
    // A radio that needs a moment (Bluetooth pairing, a firmware still
    // booting) is no fault yet: start-up keeps asking, within its timeout.
    if (const auto& f = link_.fault(); f && f->kind == io::LinkFaultKind::kSilent) {
      startup_link_note_ = io::describe(*f);
      link_.clear_fault();
    }
    if (!cfg_.link.legacy && !link_.firmware_version() && t >= next_version_query_t_) {
      out += link_.query_version(t);
      next_version_query_t_ = t + 1.0;
    }
    // Ready once the pose is known, the firmware said who it is, and it
    // acknowledges motion commands (our zero-motion heartbeat).
    ready_ = start_pose_.has_value() &&
             (cfg_.link.legacy || (link_.firmware_version().has_value() && link_.link_ok(t)));
    if (ready_) {
      link_grace_until_ = t + cfg_.link.ack_timeout;
      event(fmt::format("vehicle found at ({:.1f}, {:.1f}, {:.3f}); firmware {}", start_pose_->x,
                        start_pose_->y, start_pose_->phi,
                        cfg_.link.legacy ? "legacy (no replies)" : *link_.firmware_version()),
            t);
    }
    // Zero motion keeps the firmware's command watchdog satisfied while we look.
    out += link_.motion({}, t);
    out += telemetry_request(t);
    estimator_.command(t, {});
    publish(t, {});
    return out;
  }

  apply_plan(t);
  check_faults(t);
  check_mission_time(t);
  safety_decide(t);
  attend(t);

  Twist2 cmd{};
  if (mode_ == Mode::kMoving || mode_ == Mode::kPaused || mode_ == Mode::kStopping) {
    if (ref_) {
      if (mode_ == Mode::kMoving && plan_ticket_ == 0 && !obstacle_hold_)
        turn_back_before_the_goal(t);
      const TrajectoryState ref = ref_->at(t);
      cmd = follow(t, ref);
      const bool ended = t >= ref_->end();
      if (ended && after_stop_ != After::kNothing) {
        const After next = after_stop_;
        after_stop_ = After::kNothing;
        if (next == After::kResume) {
          start_resume(t);
        } else {
          request_plan(t, rest_state(ref_->traj.at(ref_->traj.duration()).pose), -1);
        }
      } else if (ended && mode_ == Mode::kMoving && plan_ticket_ == 0 && !obstacle_hold_) {
        // A turned heading (turn_towards_a_seeing_sonar) turns back at rest first:
        // docking starts on the goal's heading.
        if (std::abs(angle_diff(turn_.to, 0.0)) > 1e-9) {
          turn_ = turn_back(t);
          event(fmt::format("mission {}: at the goal: the heading turns back {:+.0f} deg",
                            mission_->id, (turn_.to - turn_.from) * 180.0 / std::numbers::pi),
                t);
        }
        if (t < turn_.end() + cfg_.turn_lead) {
          // Docking's statistics start after the turn has settled (turn_lead: the
          // vehicle's lag): samples taken while the heading still turned made its
          // heading bound too wide (not_settled, 2 of 20 runs).
          recent_samples_.clear();
          recent_odometry_.clear();
          cmd = follow(t, ref);
        } else {
          cmd = at_goal(t);
        }
      } else if (ended && mode_ == Mode::kStopping) {
        mode_ = Mode::kIdle;
        ref_.reset();
        cmd = {};
      }
      if (obstacle_hold_ || mode_ == Mode::kPaused) cmd = gentle_correction(t, cmd);
    }
  }
  // No mission drives: the next plan starts from the heading as it is.
  if (mode_ != Mode::kMoving && mode_ != Mode::kPaused && mode_ != Mode::kStopping) {
    turn_ = {};
    look_from_.reset();  // a look's turn ends with it
  }
  if (mode_ == Mode::kFault || mode_ == Mode::kEstop) {
    cmd = {};
  } else {
    // Also at rest: zero motion commands are the link's heartbeat, and their
    // acknowledgements are how we know the vehicle obeys.
    out += link_.motion(cmd, t);
    out += telemetry_request(t);
  }
  estimator_.command(t, cmd);
  publish(t, cmd);
  return out + std::exchange(pending_out_, {});
}

void MissionEngine::tracker_input(const TickInput& in) {
  if (!in.tracker) return;
  const TrackerReading& r = *in.tracker;
  switch (r.kind) {
    case TrackerReading::Kind::kPose: {
      // Captured about one latency plus half the request's round trip before it arrived.
      const double tc = r.t_receive - cfg_.tracker_latency - 0.5e-3 * r.round_trip_ms;
      const Pose2 vehicle = vehicle_pose_from_body(cfg_.mount, r.body);
      if (!ready_ || !start_pose_) {
        acquisition_.add(tc, vehicle);
        if (const Acquisition a = acquisition_.result(tc); a.ready()) {
          start_pose_ = a.pose;
          estimator_.measurement(a.t, a.pose);
          last_accepted_t_ = a.t;
        }
      } else {
        const auto u = estimator_.measurement(tc, vehicle);
        if (u == Estimator::Update::kAccepted || u == Estimator::Update::kResynced)
          last_accepted_t_ = tc;
        if (u == Estimator::Update::kAccepted) docking_sample(tc, vehicle);
      }
      break;
    }
    case TrackerReading::Kind::kDropout:
      ++dropouts_;
      break;
    case TrackerReading::Kind::kGarbage:
      if (ready_)
        raise(FaultCode::kTrackerGarbage, "the tracker answered garbage: " + r.message, in.t);
      break;
  }
}

void MissionEngine::check_faults(double t) {
  if (mode_ == Mode::kFault || mode_ == Mode::kEstop) return;
  if (const auto f = link_.fault()) {
    raise(fault_code_of(*f), io::describe(*f), t);
    return;
  }
  if (!link_.link_ok(t) && t >= link_grace_until_) {
    raise(FaultCode::kLinkSilent, "the vehicle does not acknowledge motion commands", t);
    return;
  }
  // At rest without a mission, a tracker gap is no reason to latch a fault:
  // nothing moves, missions are refused until the pose is back (submit), and
  // the state says so. While a mission runs, it is a fault.
  if (mode_ == Mode::kIdle && !(mission_ && !mission_->ended())) return;
  switch (estimator_.status(t)) {
    case EstimatorStatus::kDisagreement: {
      const auto d = estimator_.disagreement();
      raise(FaultCode::kTrackerDisagreement,
            fmt::format("the tracker disagrees with the wheels for more than {:.0f} ms{}: a "
                        "reflection, or the vehicle was moved",
                        1e3 * cfg_.estimator.bridge_time,
                        d ? fmt::format(" (by {:.0f} mm)", d->position().norm()) : ""),
            t);
      return;
    }
    case EstimatorStatus::kLost:
    case EstimatorStatus::kUninitialised:
      raise(FaultCode::kPoseLost,
            fmt::format("no valid tracker pose for more than {:.0f} ms",
                        1e3 * cfg_.estimator.bridge_time),
            t);
      return;
    default:
      break;
  }
  if (ref_ && mode_ != Mode::kIdle) {
    const double dev = (estimator_.pose_at(t).position() - ref_->at(t).pose.position()).norm();
    if (dev > cfg_.max_deviation)
      raise(FaultCode::kDeviation,
            fmt::format("{:.0f} mm from the reference (limit {:.0f} mm): blocked or slipping", dev,
                        cfg_.max_deviation),
            t);
  }
}

Twist2 MissionEngine::gentle_correction(double t, Twist2 cmd) const {
  // Braking for a hold or a pause, and at rest afterwards: the vehicle follows the
  // braking reference's feed-forward, but its correction on top (the stop's overshoot of
  // a few mm, pulled back at the controller's gain) stays slow.
  const Twist2 ff = ref_->at(std::min(t + controller_->lead(), ref_->end())).velocity;
  const Pose2 heading{0, 0, estimator_.pose_at(t).phi};
  const Twist2 world = vehicle_to_world(heading, cmd);
  const Twist2 correction =
      limit_linear({world.vx - ff.vx, world.vy - ff.vy, 0}, cfg_.hold_correction_speed);
  return world_to_vehicle(heading, {ff.vx + correction.vx, ff.vy + correction.vy, world.omega});
}

bool MissionEngine::held_at_rest(double t) const {
  return ref_ && t >= ref_->end() && (obstacle_hold_ || mode_ == Mode::kPaused);
}

Twist2 MissionEngine::follow(double t, const TrajectoryState& ref) {
  // Feed-forward taken ahead on the reference, to make up for the wheels' lag.
  const double t_ff = std::min(t + controller_->lead(), ref_->end());
  if (!layer_ || !sonar_reports_) {
    const Twist2 ff = ref_->at(t_ff).velocity;
    return controller_->command({t, ref, ff, estimator_.pose_at(t)}, cfg_.kinematics);
  }
  // With sonars: the heading swings across the blind sectors (docs/safety.md). The
  // swing's and the turn's own time runs on past the path's end: a turn back that
  // goes on after it (near the goal) kept its rate at the end as feed-forward, and
  // the heading overshot by 0.3-0.6 rad before docking pulled it back.
  const Twist2 ff = swung(ref_->at(t_ff), t + controller_->lead()).velocity;
  return controller_->command({t, swung(ref, t), ff, estimator_.pose_at(t)}, cfg_.kinematics);
}

TrajectoryState MissionEngine::swung(const TrajectoryState& ref, double t,
                                     const safety::HeadingTurn& turn) const {
  return safety::sweep_heading(cfg_.heading_sweep, ref, t, scene_.limits.omega, scene_.limits.alpha,
                               mission_ ? std::optional(mission_->goal.position()) : std::nullopt,
                               sweep_schedule_, turn, attention_);
}

safety::HeadingTurn MissionEngine::turn_back(double t) const {
  return turn_from_now(0.0, t);
}

safety::HeadingTurn MissionEngine::turn_from_now(double to, double t) const {
  const double now = turned(t);
  return safety::make_turn(now, now + angle_diff(to, now), t,
                           safety::turn_limits(scene_.limits, cfg_.kinematics, kPlannedWheelShare));
}

double MissionEngine::turned(double t) const {
  return safety::turn_at(turn_, t).angle;
}

Pose2 MissionEngine::planned_pose(double t) const {
  Pose2 p = estimator_.pose_at(t);
  p.phi -= turned(t);
  return p;
}

// ---------------------------------------------------------------- planning

void MissionEngine::request_plan(double t, const TrajectoryState& from, double handover_t,
                                 double speed_cap, double max_time) {
  // Every way out of a hold plans (resume, detour, a new mission): a look's turn ends here.
  look_back(t);
  PlanJob job;
  job.speed_cap = speed_cap;
  job.max_time = max_time;
  requested_cap_ = speed_cap;
  job.ticket = ++ticket_counter_;
  job.from = from;
  job.goal = mission_->goal;
  // A replan (new speed cap, obstacles) starts where the reference is: the via points it has
  // passed are behind it and must not be driven to again; so must their legs' caps.
  const std::size_t passed = std::min(mission_->via_passed, mission_->via.size());
  job.via.assign(mission_->via.begin() + static_cast<std::ptrdiff_t>(passed), mission_->via.end());
  if (!mission_->leg_speed.empty())
    job.leg_speed.assign(mission_->leg_speed.begin() + static_cast<std::ptrdiff_t>(passed),
                         mission_->leg_speed.end());
  if (!mission_->via_deviation.empty())
    job.via_deviation.assign(mission_->via_deviation.begin() + static_cast<std::ptrdiff_t>(passed),
                             mission_->via_deviation.end());
  plan_ticket_ = job.ticket;
  plan_handover_ = handover_t;
  plan_requested_t_ = t;
  outcome_.reset();
  exec_->submit(job);
}

void MissionEngine::apply_plan(double t) {
  if (plan_ticket_ == 0) return;
  if (auto o = exec_->poll(); o && o->ticket == plan_ticket_) outcome_ = std::move(o);
  if (!outcome_ && plan_handover_ < 0 && t - plan_requested_t_ > 2 * cfg_.planner.max_time + 1.0) {
    // From rest nothing is lost by waiting, but not for ever: the planner's
    // own budget (twice max_time with margin reduction) has long passed.
    plan_ticket_ = 0;
    end_mission(MissionStatus::kFailed, "failed: planning did not finish in time", t);
    return;
  }
  if (!outcome_) {
    // A plan that misses its handover cannot start from the state it was
    // planned for: ask again from further ahead, a bounded number of times.
    if (plan_handover_ >= 0 && t > plan_handover_) {
      if (++late_plans_ > 3) {
        stop_mission(MissionStatus::kFailed, "failed: planning did not finish in time", t);
        return;
      }
      const double horizon = cfg_.handover * std::pow(2.0, late_plans_);
      request_plan(t, ref_->at(t + horizon), t + horizon, requested_cap_,
                   obstacle_plan_ ? cfg_.obstacle_plan_time : 0.0);
    }
    return;
  }
  if (plan_handover_ >= 0 && t < plan_handover_) return;  // follow the old reference until then
  PlanOutcome o = std::move(*outcome_);
  outcome_.reset();
  plan_ticket_ = 0;
  late_plans_ = 0;
  if (!o.ok && o.needs_rest) {
    // The turn out of the current motion would not be free: stop on the
    // current path (which is free), then plan from rest.
    event("replanning from rest: " + o.message, t);
    if (obstacle_plan_ && detour_optional_) {
      obstacle_plan_failed(t, o.message);  // an early detour: drive on, try again
      return;
    }
    if (obstacle_plan_) {
      // Around a detected obstacle: a protective stop, and at rest the
      // obstacle safety decides when to go on (it may be closing in).
      obstacle_plan_ = false;
      safety_hold(t, "replanning from rest: " + o.message);
      return;
    }
    stop_along_path(t);
    after_stop_ = After::kReplan;
    return;
  }
  if (!o.ok && obstacle_plan_) {
    obstacle_plan_failed(t, o.message);  // blocked, not failed: keep trying
    return;
  }
  if (!o.ok) {
    end_mission(MissionStatus::kFailed, "failed: planning: " + o.message, t);
    if (ref_ && mode_ == Mode::kMoving) {
      stop_along_path(t);
      mode_ = Mode::kStopping;
    } else {
      mode_ = Mode::kIdle;
    }
    return;
  }
  double t0 = plan_handover_ >= 0 ? plan_handover_ : t;
  // From rest, a way that needs a sonar that does not see may be driven with the
  // heading turned so that one that sees looks there (turned before it starts).
  if (const TrajectoryState s0 = o.trajectory->at(0);
      s0.velocity.linear().norm() < 1e-9 && std::abs(s0.velocity.omega) < 1e-9)
    turn_towards_a_seeing_sonar(*o.trajectory, std::max(t, t0), t0);
  if (obstacle_plan_) {
    // A way around that needs a sonar that does not see would stop at once
    // where it turns that way (fail safe): not taken; blocked, tried again.
    if (const std::string blind = needs_a_blind_sonar(*o.trajectory, t0, turn_); !blind.empty()) {
      obstacle_plan_failed(t, blind);
      safety_reason_ = blind;  // no obstacle in the way: a sensor
      return;
    }
    // From rest: one the field would stop at once is no way out (the next
    // try backs off first, back_off).
    if (const std::string stop =
            plan_handover_ < 0 ? stopped_by_the_field(*o.trajectory, t0, turn_) : "";
        !stop.empty()) {
      obstacle_plan_failed(t, stop);
      field_refused_ = true;
      return;
    }
  }
  obstacle_plan_applied();
  ref_ = ActiveReference{std::move(*o.trajectory), t0};
  paused_.reset();
  path_ = std::move(o.path);
  trajectory_samples_.clear();
  mode_ = Mode::kMoving;
  mission_->status = MissionStatus::kActive;
  if (mission_->total_length <= 0) mission_->total_length = ref_->traj.path().length();
  if (!mission_->planned_duration_s) mission_->planned_duration_s = ref_->traj.duration();
  for (const auto& w : o.warnings) event(fmt::format("mission {}: {}", mission_->id, w), t);
  event(fmt::format("mission {}: path of {:.0f} mm, {:.1f} s (planned in {:.1f} ms)", mission_->id,
                    ref_->traj.path().length(), ref_->traj.duration(), o.compute_ms),
        t);
}

void MissionEngine::stop_along_path(double t, double brake_a) {
  if (!ref_) return;
  ref_ = ActiveReference{ref_->traj.stop_at(t - ref_->t0, brake_a), t};
  trajectory_samples_.clear();
}

void MissionEngine::start_resume(double t) {
  look_back(t);  // an operator's pause during a look (resume_along plans nothing)
  if (!paused_ || !ref_) {
    request_plan(t, rest_state(planned_pose(t)), -1);
    return;
  }
  const TrajectoryState here = ref_->at(t);
  auto r = resume_along(paused_->traj, here.path_position, here.pose.phi);
  if (!r) {
    request_plan(t, rest_state(here.pose), -1);
    return;
  }
  ref_ = ActiveReference{std::move(r).take(), t};
  paused_.reset();
  trajectory_samples_.clear();
  mission_->status = MissionStatus::kActive;
  event(fmt::format("mission {} resumed", mission_->id), t);
}

// ---------------------------------------------------------------- commands

CommandResult MissionEngine::result(CommandResult::Kind k, std::string message,
                                    std::string field) const {
  CommandResult r;
  r.kind = k;
  r.message = std::move(message);
  r.field = std::move(field);
  r.mode = mode_;
  r.mission_id = mission_ ? mission_->id : 0;
  return r;
}

std::pair<std::string, std::string> MissionEngine::validate(const MissionRequest& req) const {
  auto check = [&](Vec2 p) -> std::string {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return "must be finite numbers";
    if (const ConfigurationSpace& space = world_->space; !space.point_free(p))
      return fmt::format("not reachable by the vehicle: {}", space.explain(p));
    return {};
  };
  if (!finite(req.goal)) return {"goal", "must be finite numbers"};
  if (auto e = check(req.goal.position()); !e.empty()) return {"goal", e};
  for (const auto& [name, tol] : {std::pair{"position_tolerance", req.position_tolerance},
                                  std::pair{"heading_tolerance", req.heading_tolerance}})
    if (tol && !(std::isfinite(*tol) && *tol > 0)) return {name, "must be a finite number > 0"};
  if (req.via.size() > kMaxVia) return {"via", fmt::format("at most {} via points", kMaxVia)};
  for (std::size_t i = 0; i < req.via.size(); ++i) {
    const std::string name = fmt::format("via[{}]", i);
    if (auto e = check(req.via[i]); !e.empty()) return {name, e};
  }
  if (!req.leg_speed.empty() && req.leg_speed.size() != req.via.size() + 1)
    return {"leg_speed", fmt::format("needs {} entries (one per leg), got {}", req.via.size() + 1,
                                     req.leg_speed.size())};
  for (std::size_t i = 0; i < req.leg_speed.size(); ++i)
    if (!std::isfinite(req.leg_speed[i]) || req.leg_speed[i] < 0)
      return {fmt::format("leg_speed[{}]", i), "must be a finite speed >= 0 (0: no cap)"};
  if (!req.via_deviation.empty() && req.via_deviation.size() != req.via.size())
    return {"via_deviation", fmt::format("needs {} entries (one per via point), got {}",
                                         req.via.size(), req.via_deviation.size())};
  for (std::size_t i = 0; i < req.via_deviation.size(); ++i)
    if (!std::isfinite(req.via_deviation[i]) || req.via_deviation[i] < 0)
      return {fmt::format("via_deviation[{}]", i),
              "must be a finite distance >= 0 mm (0: the scene's blend tolerance)"};
  return {};
}

CommandResult MissionEngine::submit(const MissionRequest& req, double t) {
  using K = CommandResult::Kind;
  if (!ready_) return result(K::kUnavailable, "the service is starting: " + startup_status(t));
  if (mode_ == Mode::kEstop)
    return result(K::kConflict, "E-stop latched: unlock first (POST /api/unlock)");
  if (mode_ == Mode::kFault)
    return result(K::kConflict, fmt::format("fault: {}: unlock first (POST /api/unlock)",
                                            errors_.empty() ? "?" : errors_.back().message));
  if (const auto [field, why] = validate(req); !field.empty())
    return result(K::kInvalid, fmt::format("{}: {}", field, why), field);
  if (mode_ == Mode::kIdle && estimator_.status(t) != EstimatorStatus::kTracking &&
      estimator_.status(t) != EstimatorStatus::kBridging)
    return result(K::kUnavailable, fmt::format("the tracker has no valid pose of the vehicle ({})",
                                               estimator_status_name(estimator_.status(t))));

  if (mission_ && !mission_->ended())
    end_mission(MissionStatus::kCancelled,
                fmt::format("cancelled: replaced by mission {}", next_id_), t);
  MissionInfo m;
  m.id = next_id_++;
  m.goal = req.goal;
  m.via = req.via;
  m.leg_speed = req.leg_speed;
  m.via_deviation = req.via_deviation;
  m.started_t = t;
  m.position_tolerance_mm = req.position_tolerance.value_or(cfg_.position_tolerance);
  m.heading_tolerance_rad = req.heading_tolerance.value_or(cfg_.heading_tolerance);
  mission_ = m;
  docking_.reset();
  if (mode_ == Mode::kIdle) controller_->reset();  // nothing held over from the last mission
  via_closest_ = 1e300;
  after_stop_ = After::kNothing;
  late_plans_ = 0;
  if (ref_ && mode_ != Mode::kIdle) {
    // Moving (or stopping): continue from the reference a short horizon ahead.
    const double th = t + cfg_.handover;
    request_plan(t, ref_->at(th), th);
    ++mission_->replans;
  } else {
    request_plan(t, rest_state(planned_pose(t)), -1);
  }
  event(fmt::format("mission {} to ({:.0f}, {:.0f}, {:.2f}){}", m.id, req.goal.x, req.goal.y,
                    req.goal.phi,
                    req.via.empty() ? "" : fmt::format(" via {} points", req.via.size())),
        t);
  auto r = result(K::kOk, "accepted");
  r.mission_id = m.id;
  return r;
}

CommandResult MissionEngine::pause(double t) {
  using K = CommandResult::Kind;
  if (mode_ != Mode::kMoving)
    return result(K::kConflict, fmt::format("cannot pause while {}", mode_name(mode_)));
  docking_.reset();  // resume drives to the goal again and docks afresh
  plan_ticket_ = 0;  // a pending replan is dropped; resume plans again if needed
  outcome_.reset();
  if (ref_) {
    if (after_stop_ == After::kNothing && !obstacle_hold_) paused_ = ref_;
    if (!obstacle_hold_ || t < ref_->end()) stop_along_path(t);
  }
  obstacle_hold_ = false;
  after_stop_ = After::kNothing;
  mode_ = Mode::kPaused;
  if (mission_) mission_->status = MissionStatus::kPaused;
  event("paused", t);
  return result(K::kOk, "paused");
}

CommandResult MissionEngine::resume(double t) {
  using K = CommandResult::Kind;
  if (mode_ != Mode::kPaused)
    return result(K::kConflict, fmt::format("cannot resume while {}", mode_name(mode_)));
  mode_ = Mode::kMoving;
  if (mission_) mission_->status = MissionStatus::kActive;
  if (ref_ && t < ref_->end()) {
    after_stop_ = After::kResume;  // still braking: continue once at rest
  } else {
    start_resume(t);
  }
  return result(K::kOk, "resumed");
}

CommandResult MissionEngine::cancel(double t) {
  using K = CommandResult::Kind;
  const bool planning = mode_ == Mode::kIdle && mission_ && !mission_->ended();
  if (mode_ != Mode::kMoving && mode_ != Mode::kPaused && !planning)
    return result(K::kConflict, fmt::format("no mission to cancel while {}", mode_name(mode_)));
  stop_mission(MissionStatus::kCancelled, "cancelled", t);
  return result(K::kOk, "cancelled");
}

void MissionEngine::stop_mission(MissionStatus status, const std::string& reason, double t) {
  plan_ticket_ = 0;
  outcome_.reset();
  after_stop_ = After::kNothing;
  paused_.reset();
  if (mission_ && !mission_->ended()) end_mission(status, reason, t);
  stop_along_path(t);
  mode_ = ref_ ? Mode::kStopping : Mode::kIdle;
}

void MissionEngine::check_mission_time(double t) {
  const double dt = last_tick_t_ < 0 ? 0.0 : std::clamp(t - last_tick_t_, 0.0, 1.0);
  last_tick_t_ = t;
  if (!mission_ || mission_->ended()) return;
  if (mission_->id != mission_clock_id_) {  // a new mission (also one that replaced another)
    mission_clock_id_ = mission_->id;
    mission_running_s_ = 0;
  }
  if (mode_ != Mode::kPaused) mission_running_s_ += dt;
  if (!(cfg_.mission_time_limit > 0) || mission_running_s_ <= cfg_.mission_time_limit) return;
  // Faults and the E-stop end it themselves; paused, it does not count.
  if (mode_ == Mode::kFault || mode_ == Mode::kEstop || mode_ == Mode::kPaused) return;
  stop_mission(MissionStatus::kFailed,
               fmt::format("failed: timed out: not reached within {:g} s", cfg_.mission_time_limit),
               t);
}

CommandResult MissionEngine::estop(double t) {
  pending_out_ += link_.estop(t);
  if (mode_ != Mode::kEstop) {
    errors_.push_back({FaultCode::kEstop, "E-stop", t});
    event("E-STOP", t);
  }
  if (mission_ && !mission_->ended()) end_mission(MissionStatus::kFailed, "failed: estop", t);
  mode_ = Mode::kEstop;
  ref_.reset();
  paused_.reset();
  plan_ticket_ = 0;
  outcome_.reset();
  after_stop_ = After::kNothing;
  return result(CommandResult::Kind::kOk, "E-stop sent");
}

CommandResult MissionEngine::unlock(double t) {
  using K = CommandResult::Kind;
  if (mode_ != Mode::kEstop && mode_ != Mode::kFault) return result(K::kOk, "nothing to unlock");
  if (estimator_.lost(t))
    return result(
        K::kConflict,
        "cannot unlock: the tracker has no valid pose of the vehicle (check the markers)");
  if (!link_connected_)
    return result(K::kConflict, "cannot unlock: the serial port to the vehicle is not open");
  link_.clear_fault();
  pending_out_ += link_.unlock(t);
  // The first acknowledgement after the unlock is on its way: no "silent" before it is due.
  link_grace_until_ = t + cfg_.link.ack_timeout;
  errors_.clear();
  controller_->reset();
  mode_ = Mode::kIdle;
  ref_.reset();
  event("unlocked", t);
  return result(K::kOk, "unlocked");
}

void MissionEngine::begin_shutdown(double t) {
  if (mode_ == Mode::kIdle && mission_ && !mission_->ended()) {  // still planning
    plan_ticket_ = 0;
    end_mission(MissionStatus::kCancelled, "cancelled: the service is shutting down", t);
  }
  if (mode_ == Mode::kMoving || mode_ == Mode::kPaused)
    stop_mission(MissionStatus::kCancelled, "cancelled: the service is shutting down", t);
}

bool MissionEngine::at_rest() const {
  return !ref_ || mode_ == Mode::kFault || mode_ == Mode::kEstop;
}

std::string MissionEngine::startup_status(double t) const {
  if (ready_) return "ready";
  std::string why;
  if (!start_pose_) why = "the tracker does not see the vehicle: " + acquisition_.result(t).message;
  if (!cfg_.link.legacy && !link_.firmware_version())
    why += std::string(why.empty() ? "" : "; ") + "the firmware has not answered $I";
  else if (!cfg_.link.legacy && !link_.link_ok(t))
    why +=
        std::string(why.empty() ? "" : "; ") + "the firmware does not acknowledge motion commands";
  if (!startup_link_note_.empty()) why += " (" + startup_link_note_ + ")";
  return why;
}

// ---------------------------------------------------------------- bookkeeping

std::string MissionEngine::telemetry_request(double t) {
  if (cfg_.link.legacy || cfg_.telemetry_period <= 0 || t < next_telemetry_t_) return {};
  // Docking asks more often: rest is seen sooner from the wheels, and the
  // reference's slow end (which docking uses too) is interpolated finer.
  const bool docking_soon =
      docking_ || (ref_ && mode_ == Mode::kMoving && t >= ref_->end() - cfg_.docking.approach);
  next_telemetry_t_ =
      t + (docking_soon ? std::min(cfg_.telemetry_period, cfg_.docking.telemetry_period)
                        : cfg_.telemetry_period);
  return link_.status_request(t);
}

FaultCode MissionEngine::fault_code_of(const io::LinkFault& f) {
  switch (f.kind) {
    case io::LinkFaultKind::kMotionRejected:
      return FaultCode::kLinkRejected;
    case io::LinkFaultKind::kAlarm:
      return FaultCode::kFirmwareAlarm;
    case io::LinkFaultKind::kWatchdogTimeout:
      return FaultCode::kFirmwareTimeout;
    case io::LinkFaultKind::kSilent:
      return FaultCode::kLinkSilent;
    case io::LinkFaultKind::kReboot:
      return FaultCode::kFirmwareReboot;
    case io::LinkFaultKind::kGarbage:
      return FaultCode::kLinkGarbage;
    case io::LinkFaultKind::kDisconnected:
      return FaultCode::kLinkDisconnected;
  }
  return FaultCode::kLinkSilent;
}

void MissionEngine::end_mission(MissionStatus status, const std::string& reason, double t) {
  if (!mission_ || mission_->ended()) return;
  docking_.reset();
  mission_->status = status;
  mission_->end_reason = reason;
  mission_->ended_t = t;
  mission_->eta_s = 0;
  const Pose2 est = estimator_.pose_at(t);
  mission_->final_position_error_mm = (est.position() - mission_->goal.position()).norm();
  mission_->final_heading_error_rad = std::abs(angle_diff(est.phi, mission_->goal.phi));
  if (status == MissionStatus::kReached) mission_->progress = 1.0;
  obstacle_hold_ = false;
  obstacle_plan_ = false;
  backed_off_from_.clear();
  field_refused_ = false;
  touch_since_ = -1;
  speed_cap_ = 0;
  stuck_since_ = -1;
  history_.push_back(*mission_);
  while (history_.size() > cfg_.history_limit) history_.pop_front();
  event(fmt::format("mission {} {}", mission_->id, reason), t);
}

void MissionEngine::raise(FaultCode code, const std::string& message, double t) {
  errors_.push_back({code, message, t});
  event(fmt::format("FAULT {}: {}", fault_code_name(code), message), t);
  if (mission_ && !mission_->ended())
    end_mission(MissionStatus::kFailed, fmt::format("failed: {}", fault_code_name(code)), t);
  if (mode_ != Mode::kEstop) mode_ = Mode::kFault;
  ref_.reset();
  paused_.reset();
  plan_ticket_ = 0;
  outcome_.reset();
  after_stop_ = After::kNothing;
  pending_out_ += link_.stop(t);  // a controlled stop in the firmware (ramped)
}

void MissionEngine::track_via(const Vec2& reference) {
  // The path passes through every via point, but a blend may cut its corner
  // by up to the blend tolerance: a via point counts as passed once the
  // reference came near it and moves away again (or comes within 1 mm).
  // Independent of the trajectory's arc length, so it survives replans and
  // resume_along.
  MissionInfo& m = *mission_;
  while (m.via_passed < m.via.size()) {
    const double d = (reference - m.via[m.via_passed]).norm();
    const double near = std::max(20.0, 2.0 * scene_.blend_tolerance);
    if (d <= 1.0 || (via_closest_ <= near && d > via_closest_ + 2.0)) {
      ++m.via_passed;
      via_closest_ = 1e300;
      continue;
    }
    via_closest_ = std::min(via_closest_, d);
    break;
  }
}

void MissionEngine::event(const std::string& text, double t) {
  events_.push_back({++event_seq_, t, text});
  while (events_.size() > kMaxEvents) events_.pop_front();
}

void MissionEngine::publish(double t, const Twist2& command) {
  ServiceState& s = state_;
  s.t = t;
  s.mode = mode_;
  s.pose = estimator_.initialised() ? estimator_.pose_at(t) : Pose2{};
  const Pose2 heading{0, 0, s.pose.phi};
  s.velocity = vehicle_to_world(heading, command);
  s.reference = ref_ ? ref_->at(t).pose : s.pose;
  s.tracking_error_mm = (s.pose.position() - s.reference.position()).norm();
  s.speed = ref_ ? ref_->at(t).velocity.linear().norm() : 0.0;
  if (mission_) {
    if (!mission_->ended() && ref_ && mission_->total_length > 0) {
      const TrajectoryState r = ref_->at(t);
      const double remaining = std::max(0.0, ref_->traj.path().length() - r.path_position);
      mission_->progress = std::clamp(1.0 - remaining / mission_->total_length, 0.0, 1.0);
      mission_->eta_s = mode_ == Mode::kMoving ? std::max(0.0, ref_->end() - t) : 0.0;
    }
  }
  if (mission_ && !mission_->ended() && ref_) track_via(s.reference.position());
  if (mission_ && mission_->status == MissionStatus::kReached)
    mission_->via_passed = mission_->via.size();
  // Driving (VDA 5050: "driving and/or rotating"): commanded to move, unless held at rest by
  // the obstacle protection or a pause once braked (the hold's corrections of the tracker's
  // noise, a few mm/s, are not driving); a turn of the heading at rest (a look before
  // resuming, a turn towards a sonar that sees) is rotating.
  s.driving = (mode_ == Mode::kMoving || mode_ == Mode::kPaused || mode_ == Mode::kStopping) &&
              (!held_at_rest(t) || t < turn_.end()) &&
              (command.linear().norm() > 1.0 || std::abs(command.omega) > 0.005);
  s.mission = mission_;
  s.path = path_;
  if (trajectory_samples_.empty() && ref_) {
    const Path& p = ref_->traj.path();
    const int n = std::clamp(static_cast<int>(p.length() / 20.0), 2, 200);
    for (int k = 0; k <= n; ++k) trajectory_samples_.push_back(p.point_at(p.length() * k / n));
  }
  s.trajectory = ref_ ? trajectory_samples_ : std::vector<Vec2>{};
  s.firmware.state = std::string(io::state_name(link_.firmware_state()));
  s.firmware.link_ok = link_.link_ok(t);
  s.firmware.last_reply_ms = link_.last_reply_time() ? 1e3 * (t - *link_.last_reply_time()) : -1;
  s.firmware.version = link_.firmware_version().value_or("");
  const auto& tel = link_.telemetry();
  s.firmware.have_telemetry = tel.has_value();
  if (tel) {
    for (int i = 0; i < 4; ++i) s.firmware.wheel_speed[i] = tel->report.wheel_speed[i];
    s.firmware.odometry = tel->report.odometry;
    s.firmware.sonar = tel->report.sonar;
    s.firmware.has_sonar = tel->report.has_sonar;
    s.firmware.sonar_report_t = tel->t;
  }
  s.tracker.ok = estimator_.initialised() && !estimator_.lost(t);
  s.tracker.age_ms = estimator_.initialised() ? 1e3 * (t - last_accepted_t_) : -1;
  s.tracker.accepted = static_cast<long>(estimator_.accepted());
  s.tracker.rejected = static_cast<long>(estimator_.rejected());
  s.tracker.dropouts = dropouts_;
  s.errors = errors_;
  s.virtual_obstacles = world_->virtual_obstacles;
  s.events.assign(events_.size() > kStateEvents ? events_.end() - kStateEvents : events_.begin(),
                  events_.end());
  publish_safety(t);
  s.safety = safety_info_;
  record_ = {t,           mode_,   mission_ ? mission_->id : 0, s.pose,
             s.reference, command, estimator_.initialised()};
  record_safety();
}

// ---------------------------------------------------------------- virtual obstacles

namespace {

double cross(Vec2 a, Vec2 b) {
  return a.x * b.y - a.y * b.x;
}

/// Proper or touching intersection of segments ab and cd.
bool segments_meet(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  const double d1 = cross(b - a, c - a), d2 = cross(b - a, d - a);
  const double d3 = cross(d - c, a - c), d4 = cross(d - c, b - c);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0)))
    return true;
  auto on = [](Vec2 p, Vec2 q, Vec2 r, double c) {  // r on segment pq, collinear
    return c == 0 && std::min(p.x, q.x) <= r.x && r.x <= std::max(p.x, q.x) &&
           std::min(p.y, q.y) <= r.y && r.y <= std::max(p.y, q.y);
  };
  return on(a, b, c, d1) || on(a, b, d, d2) || on(c, d, a, d3) || on(c, d, b, d4);
}

Scene with_obstacles(const Scene& base, const std::vector<Obstacle>& extra) {
  Scene s = base;
  s.obstacles.insert(s.obstacles.end(), extra.begin(), extra.end());
  return s;
}

}  // namespace

MissionEngine::PlanWorld::PlanWorld(const Scene& base, const std::vector<Obstacle>& extra,
                                    const std::vector<Obstacle>& detected_obstacles,
                                    const PlannerOptions& o,
                                    const std::optional<MecanumConfig>& wheels)
    : scene(with_obstacles(with_obstacles(base, extra), detected_obstacles)),
      virtual_obstacles(std::make_shared<const std::vector<Obstacle>>(extra)),
      detected(detected_obstacles),
      space(scene),
      lead_in(scene, -0.5 * scene.safety_margin),
      drive(scene, std::min(0.0, kTrackingAllowance - scene.safety_margin)),
      planner{&scene, &space, &lead_in, &drive, o, wheels} {}

std::shared_ptr<const MissionEngine::PlanWorld> MissionEngine::plan_world() const {
  std::lock_guard lock(world_mutex_);  // held for a pointer copy only
  return world_;
}

std::pair<std::string, std::string> MissionEngine::validate_obstacles(
    const std::vector<Obstacle>& obstacles, double t) const {
  if (obstacles.size() > kMaxVirtualObstacles)
    return {"obstacles", fmt::format("at most {} virtual obstacles", kMaxVirtualObstacles)};
  const Workspace& ws = scene_.workspace;
  const double size = std::max(ws.xmax - ws.xmin, ws.ymax - ws.ymin);
  auto inside = [&](Vec2 p) {
    return std::isfinite(p.x) && std::isfinite(p.y) && p.x >= ws.xmin && p.x <= ws.xmax &&
           p.y >= ws.ymin && p.y <= ws.ymax;
  };
  const std::optional<Vec2> here =
      estimator_.initialised() ? std::optional(estimator_.pose_at(t).position()) : std::nullopt;
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const std::string f = fmt::format("obstacles[{}]", i);
    if (const auto* c = std::get_if<CircleObstacle>(&obstacles[i])) {
      if (!inside(c->centre)) return {f, "the centre must be inside the workspace"};
      if (!std::isfinite(c->r) || c->r <= 0 || c->r > size)
        return {f + ".r", fmt::format("must be > 0 and <= {:.0f} mm", size)};
    } else {
      const auto& pts = std::get<PolygonObstacle>(obstacles[i]).points;
      if (pts.size() < 3 || pts.size() > kMaxPolygonPoints)
        return {f + ".points", fmt::format("must have 3 to {} points", kMaxPolygonPoints)};
      double area = 0;
      for (std::size_t k = 0; k < pts.size(); ++k) {
        if (!inside(pts[k]))
          return {fmt::format("{}.points[{}]", f, k), "must be inside the workspace"};
        area += cross(pts[k], pts[(k + 1) % pts.size()]);
      }
      if (std::abs(area) < 1.0) return {f + ".points", "the polygon has no area"};
      const std::size_t n = pts.size();
      for (std::size_t a = 0; a < n; ++a)
        for (std::size_t b = a + 1; b < n; ++b) {
          if (b == a + 1 || (a == 0 && b == n - 1)) continue;  // neighbours share a corner
          if (segments_meet(pts[a], pts[(a + 1) % n], pts[b], pts[(b + 1) % n]))
            return {f + ".points",
                    fmt::format("edges {} and {} cross: the polygon must be simple", a, b)};
        }
    }
    // Drawn onto the vehicle it could only be driven out of by touching it.
    if (here) {
      Scene one = scene_;
      one.obstacles = {obstacles[i]};
      if (ConfigurationSpace::vehicle_outline(one).clearance(*here) <= 0)
        return {f, "covers the vehicle's position"};
    }
  }
  return {};
}

std::string MissionEngine::remaining_collision(const Trajectory& traj, double from_s,
                                               const ConfigurationSpace& space) {
  const Path& path = traj.path();
  const double from = std::clamp(from_s, 0.0, path.length());
  const double len = path.length() - from;
  const int n = std::max(1, static_cast<int>(std::ceil(len / 10.0)));
  for (int k = 0; k <= n; ++k) {
    const Vec2 p = path.point_at(from + len * k / n);
    if (!space.point_free(p))
      return fmt::format("at ({:.0f}, {:.0f}): {}", p.x, p.y, space.explain(p));
  }
  return {};
}

void MissionEngine::replan_for_obstacles(double t) {
  late_plans_ = 0;
  if (ref_ && t < ref_->end()) {
    // Moving: from the reference a handover ahead, as a new goal would be.
    const double th = t + cfg_.handover;
    request_plan(t, ref_->at(th), th);
  } else if (ref_) {
    request_plan(t, rest_state(ref_->traj.at(ref_->traj.duration()).pose), -1);
  } else {
    request_plan(t, rest_state(planned_pose(t)), -1);
  }
  ++mission_->replans;
}

CommandResult MissionEngine::set_virtual_obstacles(const std::vector<Obstacle>& obstacles,
                                                   double t) {
  using K = CommandResult::Kind;
  if (const auto [field, why] = validate_obstacles(obstacles, t); !field.empty())
    return result(K::kInvalid, fmt::format("{}: {}", field, why), field);
  auto w = std::make_shared<const PlanWorld>(scene_, obstacles, world_->detected, cfg_.planner,
                                             plan_wheels());
  {
    std::lock_guard lock(world_mutex_);
    world_ = w;
  }
  event(fmt::format("virtual obstacles: {}", obstacles.size()), t);
  const bool active = mission_ && !mission_->ended();
  if (active && plan_ticket_ != 0 && after_stop_ == After::kNothing) {
    // A plan in flight (or waiting for its handover) may have seen the old
    // obstacles: also one from rest, while the mode is still idle.
    replan_for_obstacles(t);
  } else if (active && mode_ == Mode::kMoving && ref_ && after_stop_ == After::kNothing) {
    // The turn out of motion may use half the margin; so may the check.
    if (const std::string c =
            remaining_collision(ref_->traj, ref_->at(t).path_position, w->lead_in);
        !c.empty()) {
      event(fmt::format("mission {}: the path is blocked {}: replanning", mission_->id, c), t);
      replan_for_obstacles(t);
    }
  } else if (active && mode_ == Mode::kPaused && paused_) {
    // Where the braking reference is now is where resume would continue.
    const double s = ref_ ? ref_->at(t).path_position : 0.0;
    if (const std::string c = remaining_collision(paused_->traj, s, w->lead_in); !c.empty()) {
      // Resume would follow the blocked path: it plans afresh from rest instead.
      paused_.reset();
      event(fmt::format("mission {}: the path is blocked {}: resume replans", mission_->id, c), t);
    }
  }
  auto r = result(K::kOk, fmt::format("{} virtual obstacles", obstacles.size()));
  return r;
}

}  // namespace mecanum::service
