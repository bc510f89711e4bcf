#pragma once
// Kinematic limits of a trajectory (mm, rad, s).

#include <string>

namespace mecanum {

/// Limits of one axis: velocity, acceleration and (optional) jerk.
struct AxisLimits {
  double v = 0.0;
  double a = 0.0;
  double j = 0.0;  ///< 0 = not jerk-limited (trapezoidal profile)
};

struct Limits {
  double v = 200.0;    ///< mm/s, path speed
  double a = 150.0;    ///< mm/s^2, path acceleration (tangential and centripetal)
  double omega = 3.0;  ///< rad/s
  double alpha = 2.5;  ///< rad/s^2
  double jerk = 0.0;   ///< mm/s^3; 0 = trapezoidal, > 0 = 7-segment S-curve
  /// Default jerk when an S-curve is asked for without a value: the acceleration
  /// ramps up in a / jerk = 0.25 s, a quarter of the time to reach v at a.
  static constexpr double kDefaultJerk = 600.0;

  [[nodiscard]] AxisLimits translation() const { return {v, a, jerk}; }
  /// Rotation uses the same jerk ramp time as translation: j_rot = alpha * jerk / a.
  [[nodiscard]] AxisLimits rotation() const {
    return {omega, alpha, jerk > 0 ? alpha * jerk / a : 0.0};
  }
  /// Empty when valid, else which limit is wrong and why.
  [[nodiscard]] std::string validate() const;
};

}  // namespace mecanum
