#pragma once
// Per-wheel PI speed controller (one per motor), run every sample period.
// Anti-windup by clamping: the integral never grows past what brings the
// output to its limit, so a blocked wheel does not wind it up. A wheel asked
// to rest and at rest gets exactly PWM 0 (no creeping from a stale integral).

#include <stdint.h>

namespace mecanum_fw {

class WheelPi {
 public:
  void configure(float kp, float ki, float dt, float out_max) {
    kp_ = kp, ki_ = ki, dt_ = dt, out_max_ = out_max;
  }
  void reset() { integral_ = 0; }
  /// Setpoint and measurement in mm/s; returns the PWM duty -out_max..out_max.
  float update(float setpoint, float measured) {
    const float e = setpoint - measured;
    if (setpoint == 0.0f && measured == 0.0f) {
      integral_ = 0;
      return 0;
    }
    // Clamping anti-windup: the integral may move towards the output limits
    // only as far as makes the output reach them, never beyond.
    const float p = kp_ * e;
    float candidate = integral_ + ki_ * e * dt_;
    const float upper = out_max_ - p, lower = -out_max_ - p;
    if (candidate > upper)
      candidate = upper > integral_ ? upper : (integral_ < candidate ? integral_ : candidate);
    if (candidate < lower)
      candidate = lower < integral_ ? lower : (integral_ > candidate ? integral_ : candidate);
    integral_ = candidate;
    float out = kp_ * e + integral_;
    if (out > out_max_) out = out_max_;
    if (out < -out_max_) out = -out_max_;
    return out;
  }
  float integral() const { return integral_; }

 private:
  float kp_ = 0, ki_ = 0, dt_ = 0.01f, out_max_ = 255;
  float integral_ = 0;
};

}  // namespace mecanum_fw
