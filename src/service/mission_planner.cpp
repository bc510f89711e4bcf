#include "service/mission_planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>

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
  for (std::size_t i = 0; i + 1 < stops.size(); ++i) {
    const PlanResult leg = plan({space, stops[i], stops[i + 1]}, opts, until);
    if (!leg.ok()) {
      const std::string to = i + 2 == stops.size() ? "the goal" : fmt::format("via[{}]", i);
      out.message = fmt::format("no path to {}: {}", to, leg.message);
      return done();
    }
    out.path.insert(out.path.end(), leg.path.begin() + 1, leg.path.end());
  }
  TrajectoryRequest req{
      job.from.pose, {out.path.begin() + 1, out.path.end() - 1}, job.goal, scene->limits};
  req.blend_radius = scene->blend_radius;
  req.blend_tolerance = scene->blend_tolerance;
  req.initial_velocity = job.from.velocity;
  if (job.speed_cap > 0) req.segment_speed.assign(out.path.size() - 1, job.speed_cap);
  auto traj = plan_trajectory(req);
  if (!traj) {
    out.message = "trajectory: " + traj.error();
    return done();
  }
  const bool moving = job.from.velocity.linear().norm() > 1e-6;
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
