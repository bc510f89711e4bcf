#pragma once
// Geometric path in the plane, parametrised by arc length s (mm): straight
// lines through the given points, each corner replaced by a blend that is
// tangent to both lines, so the direction of travel is continuous wherever
// the path does not stop.
//
// Two blend shapes share one footprint (the blend leaves and rejoins the lines
// at the same distance from the corner):
//  - kArc: a circular arc (curvature jumps at its ends; fine for trapezoidal
//    profiles, whose acceleration may jump);
//  - kClothoid: a symmetric pair of clothoids (curvature grows linearly to a
//    peak and back), so the centripetal acceleration ramps up continuously and
//    the jerk stays bounded — used for jerk-limited trajectories.

#include <limits>
#include <span>
#include <vector>

#include "core/result.hpp"
#include "core/vec2.hpp"

namespace mecanum {

enum class BlendShape { kArc, kClothoid };

struct PathElement {
  enum class Kind { kLine, kArc, kClothoid };
  Kind kind = Kind::kLine;
  double s0 = 0.0;      ///< arc length at the element's start
  double length = 0.0;  ///< mm
  Vec2 start;           ///< first point
  Vec2 dir;             ///< unit tangent at the start
  double turn = 0.0;    ///< arc, clothoid: +1 counter-clockwise, -1 clockwise
  // Arc:
  Vec2 centre;
  double radius = 0.0;
  // Clothoid: |curvature| = kappa_rate * (distance from its straight end).
  double kappa_rate = 0.0;   ///< 1/mm^2
  bool leaving = false;      ///< false: curvature 0 -> peak; true: peak -> 0
  Vec2 anchor;               ///< the clothoid's zero-curvature end
  Vec2 anchor_dir;           ///< unit direction from the anchor into the clothoid
  bool stop_before = false;  ///< the path is at rest where this element starts (sharp corner)
  /// Path speed limit on this element, mm/s (per-segment caps; infinity = none).
  double speed_cap = std::numeric_limits<double>::infinity();

  [[nodiscard]] Vec2 point_at(double ds) const {
    return kind == Kind::kLine ? start + dir * ds : curved_point_at(ds);
  }
  [[nodiscard]] Vec2 tangent_at(double ds) const {
    return kind == Kind::kLine ? dir : curved_tangent_at(ds);
  }
  /// Signed curvature (1/mm, > 0 turning left) at distance ds into the element.
  [[nodiscard]] double curvature_at(double ds) const {
    switch (kind) {
      case Kind::kLine:
        return 0.0;
      case Kind::kArc:
        return turn / radius;
      case Kind::kClothoid:
        return turn * kappa_rate * (leaving ? length - ds : ds);
    }
    return 0.0;
  }
  /// Largest |curvature| on the element.
  [[nodiscard]] double max_curvature() const {
    switch (kind) {
      case Kind::kLine:
        return 0.0;
      case Kind::kArc:
        return 1.0 / radius;
      case Kind::kClothoid:
        return kappa_rate * length;
    }
    return 0.0;
  }

 private:
  [[nodiscard]] Vec2 curved_point_at(double ds) const;
  [[nodiscard]] Vec2 curved_tangent_at(double ds) const;
};

class Path {
 public:
  /// Lines through `points`; each interior corner is blended with the given
  /// shape. `blend_radius` (mm) is the arc radius, and sets the footprint of a
  /// clothoid blend; 0 = sharp corners, where the vehicle stops. With
  /// `tolerance` > 0 (mm) each corner's radius is also limited so that the
  /// blend passes the corner point at most that far away: R (1/cos(d/2) - 1)
  /// <= tolerance for a turn by d, so gentle corners get large, fast blends
  /// and sharp ones stay close to the planned path. A blend is made
  /// smaller where it would use more than half of an adjacent line; corners
  /// turning by more than 179 degrees become stops. Consecutive duplicate
  /// points are dropped.
  ///
  /// `segment_caps` (empty, or one per segment points[i] -> points[i+1]):
  /// the speed cap of each segment's line; a blend takes the lower cap of its
  /// two segments.
  ///
  /// `corner_tolerance` (empty, or one per point, mm >= 0): point i's own bound
  /// of how far its blend passes it, the lower of it and `tolerance` holding
  /// (0: `tolerance` alone); e.g. a VDA 5050 node's allowedDeviationXY.
  static Result<Path> through(std::span<const Vec2> points, double blend_radius,
                              BlendShape shape = BlendShape::kArc, double tolerance = 0.0,
                              std::span<const double> segment_caps = {},
                              std::span<const double> corner_tolerance = {});

  /// `lead` (elements starting at `start`, tangent-continuous, s0 ignored)
  /// followed by `rest`, which must start where the lead ends; `cusp`: the
  /// path is at rest between the two (it reverses there). `end` is the exact
  /// end point (the goal).
  static Path joined(Vec2 start, std::span<const PathElement> lead, const Path& rest, Vec2 end,
                     bool cusp = false);

  [[nodiscard]] double length() const { return length_; }
  [[nodiscard]] const std::vector<PathElement>& elements() const { return elements_; }
  /// Element index containing arc length s (clamped).
  [[nodiscard]] std::size_t element_at(double s) const;
  [[nodiscard]] Vec2 point_at(double s) const;
  [[nodiscard]] Vec2 start() const { return start_; }
  [[nodiscard]] Vec2 end() const { return end_; }
  /// True where the path must be at rest at the start of element i (a sharp corner).
  [[nodiscard]] bool stops_before(std::size_t i) const {
    return i < elements_.size() && elements_[i].stop_before;
  }

 private:
  std::vector<PathElement> elements_;
  double length_ = 0.0;
  Vec2 start_, end_;
};

/// Point (x along, y to the left) at arc length tau on a clothoid that starts
/// at the origin heading along +x with curvature kappa_rate * s (Fresnel
/// integrals by their power series; accurate to ~1e-12 relative for turning
/// angles up to pi/2).
Vec2 clothoid_point(double kappa_rate, double tau);

}  // namespace mecanum
