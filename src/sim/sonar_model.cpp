#include "sim/sonar_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "planning/geometry.hpp"

namespace mecanum::sim {
namespace {

/// The cone as the intersection of two half-planes through the apex (exact
/// because the full opening is < pi): n1 . (p - apex) >= 0 and n2 . (p - apex) >= 0.
struct Cone {
  Vec2 apex, left_ray, right_ray;  ///< unit directions of the two boundary rays
  Vec2 n_right, n_left;            ///< inward normals of the right and left boundary

  Cone(Vec2 a, double axis, double half) : apex(a) {
    right_ray = {std::cos(axis - half), std::sin(axis - half)};
    left_ray = {std::cos(axis + half), std::sin(axis + half)};
    n_right = {-right_ray.y, right_ray.x};  // left of the right boundary
    n_left = {left_ray.y, -left_ray.x};     // right of the left boundary
  }
  [[nodiscard]] bool contains_direction(Vec2 v) const {
    return n_right.dot(v) >= 0 && n_left.dot(v) >= 0;
  }
  /// Squared distance from the apex to the part of segment ab inside the cone; +inf if none.
  [[nodiscard]] double segment_dist_sq(Vec2 a, Vec2 b) const {
    double t0 = 0, t1 = 1;
    for (const Vec2& n : {n_right, n_left}) {
      const double fa = n.dot(a - apex), fb = n.dot(b - apex);
      if (fa < 0 && fb < 0) return std::numeric_limits<double>::infinity();
      if (fa < 0) t0 = std::max(t0, fa / (fa - fb));
      if (fb < 0) t1 = std::min(t1, fa / (fa - fb));
    }
    if (t0 > t1) return std::numeric_limits<double>::infinity();
    const Vec2 d = b - a;
    return geom::point_segment_dist_sq(apex, a + d * t0, a + d * t1);
  }
  /// Distance along `ray` from the apex to where it enters the circle (apex outside); +inf if
  /// never.
  [[nodiscard]] double ray_circle(Vec2 ray, Vec2 c, double r) const {
    const Vec2 f = apex - c;
    const double b = f.dot(ray), disc = b * b - (f.norm_sq() - r * r);
    if (disc < 0) return std::numeric_limits<double>::infinity();
    const double s = -b - std::sqrt(disc);
    return s >= 0 ? s : std::numeric_limits<double>::infinity();
  }
};

std::optional<double> nearest_in(const Cone& k, const Obstacle& shape) {
  double best = std::numeric_limits<double>::infinity();
  if (const auto* c = std::get_if<CircleObstacle>(&shape)) {
    const Vec2 to_centre = c->centre - k.apex;
    const double d = to_centre.norm();
    if (d <= c->r) return 0.0;
    // The disc's nearest point lies on the segment apex -> centre: inside the
    // cone when the centre's direction is. Otherwise the distance grows
    // monotonically away from that point along the circle, so the nearest
    // part inside the cone is where a boundary ray enters the disc.
    if (k.contains_direction(to_centre)) return d - c->r;
    best = std::min(k.ray_circle(k.right_ray, c->centre, c->r),
                    k.ray_circle(k.left_ray, c->centre, c->r));
  } else {
    // Outside the polygon, the nearest point of (polygon & cone) lies on an
    // edge inside the cone (along a boundary ray inside the polygon, the
    // distance grows from where the ray crosses an edge).
    const auto& p = std::get<PolygonObstacle>(shape).points;
    if (geom::point_in_polygon(k.apex, p)) return 0.0;
    for (std::size_t i = 0, j = p.size() - 1; i < p.size(); j = i++)
      best = std::min(best, k.segment_dist_sq(p[j], p[i]));
    best = std::sqrt(best);
  }
  if (!std::isfinite(best)) return std::nullopt;
  return best;
}

}  // namespace

std::optional<double> nearest_in_cone(Vec2 apex, double axis, double half_fov,
                                      const Obstacle& shape) {
  return nearest_in(Cone(apex, axis, half_fov), shape);
}

SonarModel::SonarModel(const Scene& scene, const SonarNoise& noise, std::uint64_t seed)
    : sonars_(scene.sonars), dynamic_(scene.dynamic_obstacles), noise_(noise), rng_(seed) {
  for (const Obstacle& o : scene.obstacles) static_.push_back({o, bounding_circle(o)});
}

std::optional<double> SonarModel::true_range(const SonarMount& sonar, const Pose2& vehicle,
                                             double t, std::span<const VehicleDisc> others) const {
  const Vec2 apex = vehicle.position() + rotate(sonar.mount.position(), vehicle.phi);
  const Cone cone(apex, vehicle.phi + sonar.mount.phi, 0.5 * sonar.fov);
  double best = std::numeric_limits<double>::infinity();
  auto consider = [&](const Obstacle& o) {
    if (const auto d = nearest_in(cone, o)) best = std::min(best, *d);
  };
  for (const Shape& s : static_)
    if ((s.bound.centre - apex).norm() - s.bound.r <= sonar.range_max) consider(s.obstacle);
  for (const DynamicObstacle& d : dynamic_)
    if (const auto o = d.at(t)) consider(*o);
  for (const VehicleDisc& v : others) consider(CircleObstacle{v.centre, v.r});
  if (best > sonar.range_max) return std::nullopt;
  return std::max(best, sonar.range_min);
}

std::optional<double> SonarModel::ping(std::uint8_t address, const Pose2& vehicle, double t,
                                       std::span<const VehicleDisc> others) {
  // Draw both numbers on every ping, so that the random sequence (and so a
  // run) does not depend on what was in range before.
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double noise = n(rng_), miss = u(rng_);
  const auto it = std::find_if(sonars_.begin(), sonars_.end(),
                               [&](const SonarMount& m) { return m.address == address; });
  if (it == sonars_.end()) return std::nullopt;
  const auto range = true_range(*it, vehicle, t, others);
  if (!range || miss < noise_.miss) return std::nullopt;
  const double sigma = noise_.sigma_relative * *range + noise_.sigma_fixed;
  return std::clamp(*range + sigma * noise, it->range_min, it->range_max);
}

}  // namespace mecanum::sim
