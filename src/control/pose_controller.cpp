#include "control/pose_controller.hpp"

#include "core/angle.hpp"
#include "core/frames.hpp"

namespace mecanum {

PoseCommand pose_control(const PoseControllerGains& gains, const MecanumConfig& kinematics,
                         const Reference& ref, const Pose2& measured, double turn) {
  const Vec2 v_world =
      ref.velocity.linear() + (ref.pose.position() - measured.position()) * gains.kp;
  const double omega = ref.velocity.omega + gains.kphi * angle_diff(ref.pose.phi, measured.phi);
  const auto in_frame = [&](double turned) {
    return world_to_vehicle({measured.x, measured.y, measured.phi + turned},
                            {v_world.x, v_world.y, omega});
  };
  Twist2 body = in_frame(turn);
  // The translation first: where the wheels cannot give both, the turn gives way
  // (the heading's swing across the sonars' blind sectors rides on the planned
  // turn, and a uniform cut would drop the vehicle behind its reference).
  double rotation = rotation_headroom_scale(kinematics, body);
  if (rotation > 0 && rotation < 1) {
    body = in_frame(turn * rotation);  // turning less, it turns less before the wheels act
    rotation = rotation_headroom_scale(kinematics, body);
    body.omega *= rotation;
  } else {
    rotation = 1;  // the translation alone is too much (or none is): uniformly, below
  }
  const double scale = saturation_scale(kinematics, body);
  return {body * scale, scale, rotation};
}

}  // namespace mecanum
