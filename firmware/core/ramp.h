#pragma once
// Acceleration limiting of the commanded body twist: the translation vector
// moves towards its target by at most accel * dt per tick (direction kept
// during the change), the rotation by at most alpha * dt. No step reaches the
// wheel controllers.

#include <math.h>

namespace mecanum_fw {

struct BodyTwist {
  float vx, vy, omega;  ///< mm/s, mm/s, rad/s in the vehicle frame
};

inline BodyTwist ramp_towards(const BodyTwist& current, const BodyTwist& target, float accel,
                              float alpha, float dt) {
  BodyTwist out = target;
  const float dx = target.vx - current.vx, dy = target.vy - current.vy;
  const float dv = sqrtf(dx * dx + dy * dy), max_dv = accel * dt;
  if (dv > max_dv) {
    out.vx = current.vx + dx * (max_dv / dv);
    out.vy = current.vy + dy * (max_dv / dv);
  }
  const float dw = target.omega - current.omega, max_dw = alpha * dt;
  if (dw > max_dw) out.omega = current.omega + max_dw;
  if (dw < -max_dw) out.omega = current.omega - max_dw;
  return out;
}

}  // namespace mecanum_fw
