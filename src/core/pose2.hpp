#pragma once
// Pose in the plane: position (mm) and heading phi (rad, counter-clockwise from
// the frame's x axis). In the world frame this is the vehicle's pose; see
// docs/conventions.md.

#include "core/vec2.hpp"

namespace mecanum {

struct Pose2 {
  double x = 0.0;    ///< mm
  double y = 0.0;    ///< mm
  double phi = 0.0;  ///< rad

  [[nodiscard]] constexpr Vec2 position() const { return {x, y}; }
  constexpr bool operator==(const Pose2&) const = default;
};

}  // namespace mecanum
