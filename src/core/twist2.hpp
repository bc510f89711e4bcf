#pragma once
// Planar velocity: linear (mm/s) and angular (rad/s, counter-clockwise > 0).
// Whether vx, vy are world- or vehicle-frame components is stated by the API
// that takes or returns a Twist2 (see core/frames.hpp for the conversions).

#include "core/vec2.hpp"

namespace mecanum {

struct Twist2 {
  double vx = 0.0;     ///< mm/s
  double vy = 0.0;     ///< mm/s
  double omega = 0.0;  ///< rad/s

  [[nodiscard]] constexpr Vec2 linear() const { return {vx, vy}; }
  constexpr Twist2 operator+(Twist2 o) const { return {vx + o.vx, vy + o.vy, omega + o.omega}; }
  constexpr Twist2 operator*(double s) const { return {vx * s, vy * s, omega * s}; }
  constexpr bool operator==(const Twist2&) const = default;
};

/// The twist with its linear part scaled down to at most max_speed (mm/s); the rotation kept.
[[nodiscard]] inline Twist2 limit_linear(Twist2 t, double max_speed) {
  const double v = t.linear().norm();
  if (v <= max_speed) return t;
  const double s = max_speed / v;
  return {t.vx * s, t.vy * s, t.omega};
}

}  // namespace mecanum
