#pragma once
// Geometric path in the plane, parametrised by arc length s (mm): straight
// lines joined by circular blend arcs that are tangent to both lines, so the
// direction of travel is continuous wherever the path does not stop.

#include <span>
#include <vector>

#include "core/result.hpp"
#include "core/vec2.hpp"

namespace mecanum {

struct PathElement {
  enum class Kind { kLine, kArc };
  Kind kind = Kind::kLine;
  double s0 = 0.0;      ///< arc length at the element's start
  double length = 0.0;  ///< mm
  Vec2 start;           ///< first point
  Vec2 dir;             ///< line: unit direction; arc: unit tangent at the start
  Vec2 centre;          ///< arc only
  double radius = 0.0;  ///< arc only, mm
  double turn = 0.0;    ///< arc only: +1 counter-clockwise, -1 clockwise
  [[nodiscard]] Vec2 point_at(double ds) const;
  [[nodiscard]] Vec2 tangent_at(double ds) const;
  [[nodiscard]] double curvature() const { return kind == Kind::kArc ? turn / radius : 0.0; }
};

class Path {
 public:
  /// Straight lines through `points` with each interior corner replaced by an
  /// arc of radius `blend_radius` (mm; 0 = sharp corners, the vehicle stops
  /// there). A radius is reduced where the arc would use more than half of an
  /// adjacent line; corners turning by more than ~179 degrees become stops.
  /// Consecutive duplicate points are dropped.
  static Result<Path> through(std::span<const Vec2> points, double blend_radius);

  [[nodiscard]] double length() const { return length_; }
  [[nodiscard]] const std::vector<PathElement>& elements() const { return elements_; }
  /// Element index containing arc length s (clamped).
  [[nodiscard]] std::size_t element_at(double s) const;
  [[nodiscard]] Vec2 point_at(double s) const;
  [[nodiscard]] Vec2 start() const { return start_; }
  [[nodiscard]] Vec2 end() const { return end_; }
  /// True where the path must stop between element i-1 and element i (sharp corner).
  [[nodiscard]] bool stops_before(std::size_t i) const { return i < stop_before_.size() && stop_before_[i]; }

 private:
  std::vector<PathElement> elements_;
  std::vector<bool> stop_before_;
  double length_ = 0.0;
  Vec2 start_, end_;
};

}  // namespace mecanum
