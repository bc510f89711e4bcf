#pragma once
// Plane vector in mm (or mm/s, mm/s^2 where it is a derivative).

#include <cmath>

namespace mecanum {

struct Vec2 {
  double x = 0.0;
  double y = 0.0;

  constexpr Vec2 operator+(Vec2 o) const { return {x + o.x, y + o.y}; }
  constexpr Vec2 operator-(Vec2 o) const { return {x - o.x, y - o.y}; }
  constexpr Vec2 operator-() const { return {-x, -y}; }
  constexpr Vec2 operator*(double s) const { return {x * s, y * s}; }
  constexpr Vec2 operator/(double s) const { return {x / s, y / s}; }
  constexpr Vec2& operator+=(Vec2 o) { return *this = *this + o; }
  constexpr Vec2& operator-=(Vec2 o) { return *this = *this - o; }
  constexpr bool operator==(const Vec2&) const = default;

  [[nodiscard]] constexpr double dot(Vec2 o) const { return x * o.x + y * o.y; }
  /// z component of the 3-D cross product: > 0 when `o` is counter-clockwise of *this.
  [[nodiscard]] constexpr double cross(Vec2 o) const { return x * o.y - y * o.x; }
  [[nodiscard]] constexpr double norm_sq() const { return x * x + y * y; }
  // sqrt(x^2 + y^2) rather than std::hypot: lengths here are mm-scale, far
  // from overflow, and hypot costs several times more on hot paths.
  [[nodiscard]] double norm() const { return std::sqrt(x * x + y * y); }
  [[nodiscard]] double angle() const { return std::atan2(y, x); }
};

constexpr Vec2 operator*(double s, Vec2 v) {
  return v * s;
}

/// Rotates v counter-clockwise by angle a (rad).
inline Vec2 rotate(Vec2 v, double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {c * v.x - s * v.y, s * v.x + c * v.y};
}

}  // namespace mecanum
