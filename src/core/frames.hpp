#pragma once
// Transforms between the world frame (tracker frame, counter-clockwise) and the
// vehicle frame (x forward, y left, REP 103) for a vehicle at pose `p`.

#include <cmath>

#include "core/angle.hpp"
#include "core/pose2.hpp"
#include "core/twist2.hpp"

namespace mecanum {

/// A direction (velocity, offset) given in world components, expressed in the vehicle frame.
inline Vec2 world_to_vehicle_dir(const Pose2& p, Vec2 w) {
  return rotate(w, -p.phi);
}

/// A direction given in vehicle components, expressed in the world frame.
inline Vec2 vehicle_to_world_dir(const Pose2& p, Vec2 v) {
  return rotate(v, p.phi);
}

/// A world point, expressed in the vehicle frame (relative to the vehicle centre).
inline Vec2 world_to_vehicle_point(const Pose2& p, Vec2 w) {
  return world_to_vehicle_dir(p, w - p.position());
}

/// A point given in the vehicle frame, expressed in world coordinates.
inline Vec2 vehicle_to_world_point(const Pose2& p, Vec2 v) {
  return p.position() + vehicle_to_world_dir(p, v);
}

/// World-frame twist -> vehicle-frame twist (omega is frame-independent in the plane).
inline Twist2 world_to_vehicle(const Pose2& p, const Twist2& t) {
  const Vec2 v = world_to_vehicle_dir(p, t.linear());
  return {v.x, v.y, t.omega};
}

/// Vehicle-frame twist -> world-frame twist.
inline Twist2 vehicle_to_world(const Pose2& p, const Twist2& t) {
  const Vec2 v = vehicle_to_world_dir(p, t.linear());
  return {v.x, v.y, t.omega};
}

/// Pose composition a * b: b is given relative to frame a.
inline Pose2 compose(const Pose2& a, const Pose2& b) {
  const Vec2 q = vehicle_to_world_point(a, b.position());
  return {q.x, q.y, wrap_angle(a.phi + b.phi)};
}

/// Inverse pose: inverse(a) * a == identity.
inline Pose2 inverse(const Pose2& a) {
  const Vec2 q = rotate(-a.position(), -a.phi);
  return {q.x, q.y, wrap_angle(-a.phi)};
}

/// Exact integration of a constant vehicle-frame twist over dt (rigid-body motion along an arc).
inline Pose2 integrate(const Pose2& p, const Twist2& body, double dt) {
  const double dphi = body.omega * dt;
  Vec2 d;
  if (std::abs(dphi) < 1e-9) {
    d = body.linear() * dt;  // straight line limit (error O(dphi^2))
  } else {
    const double s = std::sin(dphi) / body.omega, c = (1.0 - std::cos(dphi)) / body.omega;
    d = {s * body.vx - c * body.vy, c * body.vx + s * body.vy};
  }
  const Vec2 q = vehicle_to_world_point(p, d);
  return {q.x, q.y, p.phi + dphi};
}

}  // namespace mecanum
