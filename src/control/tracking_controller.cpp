#include "control/tracking_controller.hpp"

#include <algorithm>
#include <cmath>

#include "core/angle.hpp"
#include "core/frames.hpp"

namespace mecanum {

Twist2 CascadeController::command(const ControlInput& in, const MecanumConfig& kinematics) {
  const TrajectoryState& ref = in.reference;
  Twist2 ff = in.feedforward;
  const double dt = std::clamp(in.t - last_t_, 0.0, 0.1);
  last_t_ = in.t;
  // Integral action only while the reference moves (slip is a loss of
  // motion); at rest it would only push the vehicle past the goal.
  const double moving = std::clamp(ref.velocity.linear().norm() / 50.0, 0.0, 1.0);
  integral_ += (ref.pose.position() - in.estimate.position()) * (dt * moving);
  if (const double n = integral_.norm(); n > g_.integral_limit)
    integral_ = integral_ * (g_.integral_limit / n);
  ff.vx += g_.ki * moving * integral_.x;
  ff.vy += g_.ki * moving * integral_.y;
  return pose_control(g_.pose, kinematics, {ref.pose, ff}, in.estimate, ff.omega * g_.turn_lag)
      .body;
}

Twist2 ThesisController::command(const ControlInput& in, const MecanumConfig& kinematics) {
  if (in.t + 1e-9 < next_t_) return held_;  // its loop runs every 0.1 s; the line holds
  next_t_ = in.t + g_.period;
  const TrajectoryState& ref = in.reference;
  // Correction: P on the position, rotated into the vehicle frame (eq. 6-25..6-30).
  const Vec2 correction =
      world_to_vehicle_dir(in.estimate, (ref.pose.position() - in.estimate.position()) * g_.kp);
  // Its frame error: the feed-forward stays in world axes.
  Vec2 v = correction + ref.velocity.linear();
  if (const double n = v.norm(); n > g_.max_speed) v = v * (g_.max_speed / n);
  Twist2 body{v.x, v.y, ref.velocity.omega + g_.kphi * angle_diff(ref.pose.phi, in.estimate.phi)};
  // The firmware's saturation is the same for both controllers.
  held_ = body * saturation_scale(kinematics, body);
  return held_;
}

std::unique_ptr<TrackingController> make_controller(const std::string& name,
                                                    const CascadeGains& ours,
                                                    const ThesisGains& thesis) {
  if (name == "ours") return std::make_unique<CascadeController>(ours);
  if (name == "thesis") return std::make_unique<ThesisController>(thesis);
  return nullptr;
}

}  // namespace mecanum
