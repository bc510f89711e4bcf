#include "runtime/lockstep_run.hpp"

#include <fmt/format.h>

#include "runtime/vehicle_command.hpp"

namespace mecanum {

bool prepare_drive(const Scene& scene, const Pose2& start, const RunOptions& o, RunResult& r) {
  const ConfigurationSpace space(scene);
  const PlanResult plan_result = plan({&space, start.position(), scene.goal.position()}, o.planner);
  if (!plan_result.ok()) {
    r.status = DriveStatus::kAborted;
    r.message = "planning: " + plan_result.message;
    return false;
  }
  r.path = plan_result.path;
  TrajectoryRequest req{start, {r.path.begin() + 1, r.path.end() - 1}, scene.goal, scene.limits};
  req.blend_radius = scene.blend_radius;
  req.blend_tolerance = scene.blend_tolerance;
  auto traj = plan_trajectory(req);
  if (!traj) {
    r.status = DriveStatus::kAborted;
    r.message = "trajectory: " + traj.error();
    return false;
  }
  r.trajectory = std::move(traj).take();
  return true;
}

RunResult run_lockstep(sim::LockstepWorld& world, const RunOptions& o,
                       const std::function<void(double, sim::LockstepWorld&)>& fault) {
  RunResult r;
  const Scene& scene = world.scene();
  // The start pose comes from the tracker, not from the scene (bounded wait).
  std::optional<sim::TrackerSample> first;
  for (int k = 0; k < 100 && !(first && first->found && !first->outlier); ++k) {
    world.advance(0.01);
    first = world.tracker();
  }
  if (!first || !first->found) {
    r.status = DriveStatus::kPoseLost;
    r.message = "the tracker does not see the vehicle";
    return r;
  }
  const Pose2 start = vehicle_pose_from_body(o.drive.mount, first->body);
  if (!prepare_drive(scene, start, o, r)) return r;

  const double t0 = world.now(), dt = 1.0 / o.drive.rate_hz;
  DriveLoop loop(*r.trajectory, scene.goal, o.drive, first->t_capture - t0, first->body);
  double last_capture = first->t_capture, last_reply = 0;
  int dropouts = 0;
  const long max_ticks =
      static_cast<long>((r.trajectory->duration() + o.drive.settle_limit + 5.0) * o.drive.rate_hz);
  for (long k = 0; k < max_ticks; ++k) {
    const double t = world.now() - t0;
    if (fault) fault(t, world);
    DriveInput in;
    in.t = t;
    in.last_reply_t = last_reply;
    const auto s = world.tracker();
    if (s && s->t_capture > last_capture) {
      last_capture = s->t_capture;
      if (s->found) {
        in.tracker = s->body;
        in.tracker_capture_t = s->t_capture - t0;
      } else {
        ++dropouts;
      }
    }
    const DriveOutput out = loop.tick(in);
    r.log.push_back({t, world.vehicle().pose(), out.estimate, out.reference, out.command});
    if (out.status != DriveStatus::kRunning) {
      r.status = out.status;
      r.message = out.message;
      break;
    }
    world.host_write(velocity_command(out.command) + "\n");
    world.advance(dt);
    const std::string replies = world.host_read();
    if (!replies.empty()) last_reply = world.now() - t0;
  }
  world.host_write("S\n");  // a controlled stop in every case
  world.advance(o.stop_margin);
  finish_metrics(scene, o.drive, loop, dropouts, r);
  return r;
}

void finish_metrics(const Scene& scene, const DriveConfig& drive, const DriveLoop& loop,
                    int dropouts, RunResult& r) {
  r.metrics =
      evaluate_run(r.log, *r.trajectory, scene.goal, ConfigurationSpace::vehicle_outline(scene),
                   drive.position_tolerance, drive.heading_tolerance);
  r.metrics.reached = r.status == DriveStatus::kReached;
  r.metrics.stop_reason = r.message;
  r.metrics.tracker_outliers = static_cast<int>(loop.estimator().rejected());
  r.metrics.tracker_dropouts = dropouts;
}

}  // namespace mecanum
