#pragma once
// Angle helpers. Wrapping uses std::remainder, which is exact in floating point
// (no accumulated error for large |angle|), then maps -pi onto +pi so that the
// result lies in (-pi, pi].

#include <cmath>

#include "core/units.hpp"

namespace mecanum {

/// Wraps an angle to (-pi, pi].
inline double wrap_angle(double a) {
  double r = std::remainder(a, kTwoPi);
  if (r <= -kPi) r += kTwoPi;
  return r;
}

/// Shortest signed rotation that takes `from` to `to`, in (-pi, pi].
inline double angle_diff(double to, double from) {
  return wrap_angle(to - from);
}

/// Wraps an angle to [0, 2 pi).
inline double wrap_angle_positive(double a) {
  double r = std::fmod(a, kTwoPi);
  if (r < 0.0) r += kTwoPi;
  if (r >= kTwoPi) r = 0.0;  // fmod(-tiny) + 2 pi rounds up to 2 pi
  return r;
}

}  // namespace mecanum
