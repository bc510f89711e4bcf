#include "control/pose_controller.hpp"

#include "core/angle.hpp"
#include "core/frames.hpp"

namespace mecanum {

PoseCommand pose_control(const PoseControllerGains& gains, const MecanumConfig& kinematics,
                         const Reference& ref, const Pose2& measured, double turn) {
  const Vec2 v_world =
      ref.velocity.linear() + (ref.pose.position() - measured.position()) * gains.kp;
  const double omega = ref.velocity.omega + gains.kphi * angle_diff(ref.pose.phi, measured.phi);
  const Twist2 body = world_to_vehicle({measured.x, measured.y, measured.phi + turn},
                                       {v_world.x, v_world.y, omega});
  const double scale = saturation_scale(kinematics, body);
  return {body * scale, scale};
}

}  // namespace mecanum
