#pragma once
// Per-wheel PI speed controller in fixed point (the AVR has no FPU).
//
// Units: setpoint and measurement in Q8 encoder counts per tick; gains in
// Q16 PWM per Q8 unit (so e * gain is Q16 PWM); the integral in Q16 PWM.
// Anti-windup by clamping: the integral never grows past what brings the
// output to its limit, so a blocked wheel does not wind it up. A wheel asked
// to rest and at rest gets exactly PWM 0 (no creeping from a stale integral).

#include <stdint.h>

namespace mecanum_fw {

class WheelPi {
 public:
  void configure(int32_t gain_p, int32_t gain_i, int16_t max_pwm) {
    gain_p_ = gain_p, gain_i_ = gain_i, max_q16_ = static_cast<int32_t>(max_pwm) * 65536;
    integral_ = 0;
    // Errors beyond this saturate the output anyway; clamping them keeps
    // e * gain inside int32 for every setting the ranges allow.
    const int32_t g = gain_p > gain_i ? gain_p : gain_i;
    e_limit_ = (0x7FFFFFFF / 4) / (g > 1 ? g : 1);
    if (e_limit_ < 1) e_limit_ = 1;
  }
  void reset() { integral_ = 0; }
  /// Returns the PWM duty, -max_pwm..max_pwm.
  int16_t update(int32_t setpoint, int32_t measured) {
    if (setpoint == 0 && measured == 0) {
      integral_ = 0;
      return 0;
    }
    int32_t e = setpoint - measured;
    if (e > e_limit_) e = e_limit_;
    if (e < -e_limit_) e = -e_limit_;
    const int32_t p = e * gain_p_;
    int32_t candidate = integral_ + e * gain_i_;
    const int32_t upper = max_q16_ - p, lower = -max_q16_ - p;
    if (candidate > upper)
      candidate = upper > integral_ ? upper : (integral_ < candidate ? integral_ : candidate);
    if (candidate < lower)
      candidate = lower < integral_ ? lower : (integral_ > candidate ? integral_ : candidate);
    integral_ = candidate;
    int32_t u = p + integral_;
    if (u > max_q16_) u = max_q16_;
    if (u < -max_q16_) u = -max_q16_;
    // Round to nearest PWM step (symmetric for negative values).
    return static_cast<int16_t>(u >= 0 ? (u + 0x8000) >> 16 : -((-u + 0x8000) >> 16));
  }
  int32_t integral() const { return integral_; }

 private:
  // No default member initializers (configure() sets all): a static
  // VehicleCore then needs no start-up code on the AVR.
  int32_t gain_p_, gain_i_, max_q16_, e_limit_;
  int32_t integral_;
};

}  // namespace mecanum_fw
