#pragma once
// Pose controller: the outer loop of the cascade (the thesis' "Lageregelung").
//
//   v_world = v_ref + kp * (p_ref - p)            feed-forward + P on position
//   omega   = omega_ref + kphi * wrap(phi_ref - phi)
//   body    = R(-(phi + turn)) * v_world          into the vehicle frame where the
//                                                 command acts (turn: how far it turns first)
//   command = saturate(body)                      the turn gives way first; if the
//                                                 translation alone is too much,
//                                                 uniform (keeps the direction)
//
// The thesis added world-frame feed-forward to vehicle-frame corrections
// without rotating them; here both are summed in the world frame and rotated
// once. Pure function: no clock, no I/O.

#include "core/pose2.hpp"
#include "core/twist2.hpp"
#include "kinematics/mecanum.hpp"

namespace mecanum {

struct PoseControllerGains {
  double kp = 1.2;    ///< 1/s, position error -> velocity
  double kphi = 0.7;  ///< 1/s, heading error -> turn rate
};

/// Where the vehicle should be now and how it should be moving (world frame).
struct Reference {
  Pose2 pose;
  Twist2 velocity;  ///< world-frame vx, vy (mm/s) and omega (rad/s)
};

struct PoseCommand {
  Twist2 body;              ///< vehicle-frame command after saturation
  double saturation = 1.0;  ///< factor applied to the whole command (1 = none)
  double rotation = 1.0;    ///< factor applied to the turn alone before that (1 = none)
};

/// `turn`: how far (rad) the vehicle turns between now and when the wheels act on the
/// command; the translation is rotated into that frame, not the present one.
PoseCommand pose_control(const PoseControllerGains& gains, const MecanumConfig& kinematics,
                         const Reference& ref, const Pose2& measured, double turn = 0.0);

}  // namespace mecanum
