#include "service/mission_planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "core/frames.hpp"
#include "planning/clearance.hpp"

namespace mecanum::service {

std::string trajectory_collision(const Trajectory& traj, const ConfigurationSpace& lead_in,
                                 const ConfigurationSpace& rest, double step) {
  const Path& path = traj.path();
  const double len = path.length();
  const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
  for (int k = 0; k <= n; ++k) {
    const double s = len * k / n;
    const Vec2 p = path.point_at(s);
    const ConfigurationSpace& space = s <= traj.lead_in_length() ? lead_in : rest;
    if (!space.point_free(p))
      return fmt::format("at ({:.0f}, {:.0f}): {}", p.x, p.y, space.explain(p));
  }
  return {};
}

/// How many times more than the wheels' surface speed limit the trajectory asks
/// for at its worst (sampled every 20 ms); 1 when it stays within it.
double wheel_demand(const Trajectory& traj, const MecanumConfig& kinematics) {
  double worst = 0;
  const int n = std::max(1, static_cast<int>(std::ceil(traj.duration() / 0.02)));
  for (int k = 0; k <= n; ++k) {
    const TrajectoryState st = traj.at(traj.duration() * k / n);
    const Twist2 body = world_to_vehicle(st.pose, st.velocity);
    const double scale = saturation_scale(kinematics, body);
    worst = std::max(worst, scale > 0 ? 1.0 / scale : 1e9);
  }
  return worst;
}

PlanOutcome MissionPlanner::operator()(const PlanJob& job, const TerminationCondition& stop) const {
  const auto t_begin = std::chrono::steady_clock::now();
  PlanOutcome out;
  out.ticket = job.ticket;
  auto done = [&]() -> PlanOutcome {
    out.compute_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_begin)
            .count();
    return std::move(out);
  };
  // One search per leg: start -> via 1 -> ... -> goal.
  std::vector<Vec2> stops{job.from.pose.position()};
  stops.insert(stops.end(), job.via.begin(), job.via.end());
  stops.push_back(job.goal.position());
  out.path.push_back(stops.front());
  PlannerOptions opts = options;
  // A deadline (replanning around detected obstacles): each search gets half
  // of it and the whole job is cut at it, whatever the planner's own budget.
  const auto deadline = t_begin + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                      std::chrono::duration<double>(job.max_time));
  auto past_deadline = [&] {
    return stop() || (job.max_time > 0 && std::chrono::steady_clock::now() >= deadline);
  };
  const TerminationCondition until(past_deadline);
  if (job.max_time > 0) opts.max_time = std::min(opts.max_time, 0.5 * job.max_time);
  // A leg's speed cap holds on every polyline segment the planner made of it; a via
  // point's deviation bounds its own corner's blend.
  std::vector<double> segment_speed;
  std::vector<double> via_tolerance;  // per point of out.path (0: the scene's)
  for (std::size_t i = 0; i + 1 < stops.size(); ++i) {
    PlanningProblem problem{space, stops[i], stops[i + 1]};
    if (i == 0) {  // from a moving state: a detour that keeps to its side (planner.hpp)
      problem.start_velocity = job.from.velocity.linear();
      problem.start_acceleration = scene->limits.a;
    }
    const PlanResult leg = plan(problem, opts, until);
    if (!leg.ok()) {
      const std::string to = i + 2 == stops.size() ? "the goal" : fmt::format("via[{}]", i);
      out.message = fmt::format("no path to {}: {}", to, leg.message);
      return done();
    }
    out.path.insert(out.path.end(), leg.path.begin() + 1, leg.path.end());
    via_tolerance.resize(out.path.size(), 0.0);
    if (i < job.via_deviation.size() && job.via_deviation[i] > 0)
      // Less what tracking adds to the reference's cut, never 0 ("the scene's").
      via_tolerance.back() = std::max(0.5, job.via_deviation[i] - kTrackingAllowance);
    const double cap = i < job.leg_speed.size() && job.leg_speed[i] > 0
                           ? std::min(job.leg_speed[i], scene->limits.v)
                           : scene->limits.v;
    segment_speed.insert(segment_speed.end(), leg.path.size() - 1, cap);
  }
  TrajectoryRequest req{
      job.from.pose, {out.path.begin() + 1, out.path.end() - 1}, job.goal, scene->limits};
  req.blend_radius = scene->blend_radius;
  req.blend_tolerance = scene->blend_tolerance;
  if (!job.via_deviation.empty())
    req.via_tolerance.assign(via_tolerance.begin() + 1, via_tolerance.end() - 1);
  req.initial_velocity = job.from.velocity;
  // The mission's per-leg caps and a warning field's slow-down: the lower one holds.
  if (!job.leg_speed.empty() || job.speed_cap > 0) {
    if (job.speed_cap > 0)
      for (double& v : segment_speed) v = std::min(v, job.speed_cap);
    req.segment_speed = std::move(segment_speed);
  }
  auto traj = plan_trajectory(req);
  if (!traj) {
    out.message = "trajectory: " + traj.error();
    return done();
  }
  const bool moving = job.from.velocity.linear().norm() > 1e-6;
  // The scene's limits hold per axis; a short move with a big turn can ask the
  // wheels for more than they have together (translation and rotation share
  // one surface speed): the firmware would scale the command down and the
  // vehicle fall behind. From rest, plan it again with the limits scaled so
  // the wheels keep 10 % in reserve for the feedback (time scaling: v and
  // omega by 1/k, accelerations by 1/k^2, jerk by 1/k^3).
  if (wheels && !moving && std::abs(job.from.velocity.omega) < 1e-9) {
    MecanumConfig reserved = *wheels;
    reserved.wheel_limit *= kPlannedWheelShare;
    if (const double k = wheel_demand(*traj, reserved); k > 1.0 + 1e-9 && k < 1e3) {
      req.limits.v /= k;
      req.limits.omega /= k;
      req.limits.a /= k * k;
      req.limits.alpha /= k * k;
      req.limits.jerk /= k * k * k;
      for (double& v : req.segment_speed) v /= k;
      if (auto slower = plan_trajectory(req)) traj = std::move(slower);
    }
  }
  if (const std::string c = trajectory_collision(*traj, *lead_in_space, *drive_space); !c.empty()) {
    if (moving) {
      out.needs_rest = true;
      out.message = "the turn out of the current motion is not free " + c;
    } else {
      out.message = "the trajectory leaves the free space " + c;
    }
    return done();
  }
  out.trajectory = std::move(traj).take();
  out.ok = true;
  return done();
}

}  // namespace mecanum::service
