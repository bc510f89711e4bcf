#include "runtime/drive_loop.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/angle.hpp"

namespace mecanum {

const char* drive_status_name(DriveStatus s) {
  switch (s) {
    case DriveStatus::kRunning:
      return "running";
    case DriveStatus::kReached:
      return "goal reached";
    case DriveStatus::kPoseLost:
      return "pose lost";
    case DriveStatus::kLinkLost:
      return "link lost";
    case DriveStatus::kDeviation:
      return "deviation from the reference";
    case DriveStatus::kTrackerGarbage:
      return "tracker answered garbage";
    case DriveStatus::kNotSettled:
      return "goal not reached within the settle time";
    case DriveStatus::kAborted:
      return "aborted";
  }
  return "?";
}

int drive_status_exit_code(DriveStatus s) {
  switch (s) {
    case DriveStatus::kReached:
      return 0;
    case DriveStatus::kNotSettled:
      return 4;
    case DriveStatus::kAborted:
      return 130;
    default:
      return 5;  // a controlled stop on a fault
  }
}

DriveLoop::DriveLoop(const Trajectory& trajectory, const Pose2& goal, const DriveConfig& cfg,
                     double t_first, const Pose2& first_body)
    : traj_(trajectory), goal_(goal), cfg_(cfg), estimator_(cfg.estimator) {
  estimator_.measurement(t_first, vehicle_pose_from_body(cfg_.mount, first_body));
}

DriveOutput DriveLoop::tick(const DriveInput& in) {
  DriveOutput out;
  if (in.tracker)
    estimator_.measurement(in.tracker_capture_t, vehicle_pose_from_body(cfg_.mount, *in.tracker));
  const TrajectoryState ref = traj_.at(in.t);
  out.reference = ref.pose;
  out.estimate = estimator_.pose_at(in.t);
  auto stop = [&](DriveStatus s, std::string why) {
    status_ = s;
    out.status = s;
    out.message = std::move(why);
    out.command = {};
    estimator_.command(in.t, {});
    return out;
  };
  if (status_ != DriveStatus::kRunning) return stop(status_, "stopped");
  if (in.tracker_garbage)
    return stop(DriveStatus::kTrackerGarbage, "the tracker answered garbage: stopping");
  if (estimator_.lost(in.t))
    return stop(DriveStatus::kPoseLost,
                fmt::format("no valid tracker pose for more than {:.0f} ms: stopping",
                            1e3 * cfg_.estimator.bridge_time));
  if (in.t - in.last_reply_t > cfg_.link_timeout)
    return stop(DriveStatus::kLinkLost,
                fmt::format("the vehicle has not answered for {:.0f} ms: stopping",
                            1e3 * (in.t - in.last_reply_t)));
  const double deviation = (out.estimate.position() - ref.pose.position()).norm();
  if (deviation > cfg_.max_deviation)
    return stop(
        DriveStatus::kDeviation,
        fmt::format("{:.0f} mm from the reference (limit {:.0f} mm): blocked or slipping, stopping",
                    deviation, cfg_.max_deviation));
  const bool at_goal = (out.estimate.position() - goal_.position()).norm() <=
                           cfg_.position_tolerance - cfg_.goal_margin_position &&
                       std::abs(angle_diff(out.estimate.phi, goal_.phi)) <=
                           cfg_.heading_tolerance - cfg_.goal_margin_heading;
  if (in.t >= traj_.duration() && at_goal && !cfg_.hold)
    return stop(DriveStatus::kReached, "goal reached");
  if (in.t > traj_.duration() + cfg_.settle_limit && !cfg_.hold)
    return stop(DriveStatus::kNotSettled, "the goal tolerance was not reached in time");
  Twist2 feedforward = traj_.at(in.t + cfg_.feedforward_lead).velocity;
  const double dt = std::clamp(in.t - last_t_, 0.0, 0.1);
  last_t_ = in.t;
  // Integral action only while the reference moves (slip is a loss of motion):
  // at rest it would only push the vehicle past the goal.
  const double moving = std::clamp(ref.velocity.linear().norm() / 50.0, 0.0, 1.0);
  integral_ += (ref.pose.position() - out.estimate.position()) * (dt * moving);
  const double n = integral_.norm();
  if (n > cfg_.integral_limit) integral_ = integral_ * (cfg_.integral_limit / n);
  feedforward.vx += cfg_.ki * moving * integral_.x;
  feedforward.vy += cfg_.ki * moving * integral_.y;
  out.command =
      pose_control(cfg_.gains, cfg_.kinematics, {ref.pose, feedforward}, out.estimate).body;
  estimator_.command(in.t, out.command);
  return out;
}

}  // namespace mecanum
