#pragma once
// The kit's "Dual UltraSonic" sensors as geometry: each hears the nearest
// echo inside its cone (apex at the sensor's mount on the true vehicle pose,
// full opening angle `fov`) from static obstacles, dynamic obstacles present
// at t and other vehicles (discs). Exact: the nearest point of each shape that
// lies inside the cone, not a single ray. Range noise (sigma = 1 % of the
// range + 5 mm) and missed echoes (2 %), seeded; SonarNoise::ideal() is exact.
// The bus (addressing, timing, dead sensors) is sonar_bus_model's business.

#include <cstdint>
#include <optional>
#include <random>
#include <span>
#include <vector>

#include "planning/scene.hpp"
#include "sim/shared_hall.hpp"

namespace mecanum::sim {

struct SonarNoise {
  double sigma_relative = 0.01;  ///< share of the range (1 %)
  double sigma_fixed = 5.0;      ///< mm
  double miss = 0.02;            ///< probability that a ping hears no echo
  static SonarNoise ideal() { return {0.0, 0.0, 0.0}; }
};

/// Distance from `apex` to the nearest point of `shape` inside the cone with
/// axis angle `axis` (world frame, rad) and half opening `half_fov` in
/// (0, pi/2); 0 when the apex is inside the shape; nullopt when no part of
/// the shape is inside the cone. Cost: one pass over a polygon's edges.
std::optional<double> nearest_in_cone(Vec2 apex, double axis, double half_fov,
                                      const Obstacle& shape);

class SonarModel {
 public:
  /// Copies the scene's sonars and obstacles (static and dynamic).
  SonarModel(const Scene& scene, const SonarNoise& noise, std::uint64_t seed);

  /// The exact range (mm) of the nearest echo for `sonar` on the vehicle at
  /// `vehicle` at time t, with `others` in the hall; nullopt: nothing within
  /// range_max. An echo nearer than range_min reads range_min (it returns
  /// before the sensor listens; reading "near" is the safe side).
  [[nodiscard]] std::optional<double> true_range(const SonarMount& sonar, const Pose2& vehicle,
                                                 double t,
                                                 std::span<const VehicleDisc> others) const;
  /// What the sensor with bus address `address` reports for one ping: the
  /// true range with noise (kept within range_min..range_max), or nullopt (no
  /// echo, a missed echo, or no sensor with that address).
  std::optional<double> ping(std::uint8_t address, const Pose2& vehicle, double t,
                             std::span<const VehicleDisc> others);
  [[nodiscard]] const std::vector<SonarMount>& sonars() const { return sonars_; }

 private:
  struct Shape {
    Obstacle obstacle;
    BoundingCircle bound;  ///< to skip shapes out of range cheaply
  };
  std::vector<SonarMount> sonars_;
  std::vector<Shape> static_;
  std::vector<DynamicObstacle> dynamic_;
  SonarNoise noise_;
  std::mt19937_64 rng_;
};

}  // namespace mecanum::sim
