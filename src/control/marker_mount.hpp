#pragma once
// Tracker body -> vehicle pose.
//
// The 2dTracker reports a marker pair as a body: origin at the larger marker,
// x axis pointing to the smaller one (DIGEST section 2). The vehicle's pose is
// its centre and forward axis; the mount says where the pair sits on it.

#include "core/angle.hpp"
#include "core/frames.hpp"
#include "core/pose2.hpp"

namespace mecanum {

struct MarkerMount {
  /// Angle of the marker axis (large -> small) in the vehicle frame, rad,
  /// counter-clockwise from forward. 0 in the thesis' set-up (small marker
  /// ahead of the large one on the forward axis).
  double heading_offset = 0.0;
  /// Position of the large marker in the vehicle frame, mm (0 = at the centre).
  Vec2 large_marker_offset{};
};

/// Vehicle pose (world frame) from the tracker body's pose (world frame).
inline Pose2 vehicle_pose_from_body(const MarkerMount& m, const Pose2& body) {
  const double phi = wrap_angle(body.phi - m.heading_offset);
  const Vec2 c = body.position() - rotate(m.large_marker_offset, phi);
  return {c.x, c.y, phi};
}

/// The tracker body's pose for a vehicle at `vehicle` (the simulator's view).
inline Pose2 body_pose_from_vehicle(const MarkerMount& m, const Pose2& vehicle) {
  const Vec2 b = vehicle_to_world_point(vehicle, m.large_marker_offset);
  return {b.x, b.y, wrap_angle(vehicle.phi + m.heading_offset)};
}

}  // namespace mecanum
