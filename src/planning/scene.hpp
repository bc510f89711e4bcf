#pragma once
// Scene files: the world a job runs in (workspace, obstacles, start, goal,
// limits). Format: docs/scene-format.md. Loading validates every key and
// reports the key path and reason ("obstacles[2].r: must be >= 0").

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "core/pose2.hpp"
#include "core/result.hpp"
#include "trajectory/limits.hpp"

namespace mecanum {

/// Safety margin (mm) when a scene has no `safety_margin` key. Derived in
/// docs/scene-format.md from the tracking error measured with `mecanum sim`
/// (largest max error 13.04 mm over the shipped scenes x 10 seeds): half the
/// margin goes to corner blends (the default blend tolerance), the other half
/// must hold twice that error, 4 x 13.04 = 52.2, rounded up to 60.
inline constexpr double kDefaultSafetyMargin = 60.0;

/// The largest limits a scene may set (the smallest: 1 mm/s, 1 mm/s^2, 0.01 rad/s,
/// 0.01 rad/s^2, 1 mm/s^3): far beyond the kit (0.6 m/s wheels), and within them a mission
/// across any workspace ends in bounded time (docs/scene-format.md).
inline constexpr Limits kMaxLimits{10000.0, 100000.0, 100.0, 1000.0, 1e7};

/// Blend radius (mm) when a scene has no `blend_radius` key: the one a blend is run
/// through at full speed, v^2 / a (twice that with a jerk limit: clothoid pairs), between
/// 100 mm and a kilometre (finite for any valid limits). Why and what it changed:
/// docs/trajectory.md "Via points".
inline double full_speed_blend_radius(const Limits& limits) {
  const double arc = limits.v / limits.a * limits.v;
  return std::clamp(limits.jerk > 0 ? 2.0 * arc : arc, 100.0, 1e6);
}

/// What a scene may cost, checked before the work (docs/scene-format.md,
/// "Limits"): a file is read only up to kMaxSceneBytes (+1, to tell a larger one),
/// and lists are counted before their elements are parsed. The polygon checks
/// are quadratic in the vertices of one polygon; 1000 of them cost ~5 ms.
inline constexpr std::size_t kMaxSceneBytes = 256 * 1024;  // the shipped scenes are < 1 KiB
inline constexpr std::size_t kMaxObstacles = 1000;
inline constexpr std::size_t kMaxPolygonPoints = 1000;
inline constexpr std::size_t kMaxSceneVertices = 20000;  ///< polygon points of all obstacles

/// Limits for the vehicle centre, mm.
struct Workspace {
  double xmin = 0, xmax = 0, ymin = 0, ymax = 0;
};

struct CircleObstacle {
  Vec2 centre;
  double r = 0;  ///< physical radius, mm (the planner inflates it)
};

struct PolygonObstacle {
  std::vector<Vec2> points;  ///< any orientation, convex or not, simple
};

using Obstacle = std::variant<CircleObstacle, PolygonObstacle>;

/// More bounds for dynamic obstacles (refused up front: every loop over a scene
/// stays bounded, and so does the cost of a sonar ping or a collision test).
inline constexpr std::size_t kMaxPathPoints = 10000;  ///< points of one obstacle's path
inline constexpr std::size_t kMaxDynamicObstacles = 1000;

/// An obstacle the planner does not know: it may move along a path (circles)
/// and may be there only for a while. Times are s since the start of the run
/// (the `t` of log.csv). docs/scene-format.md "Dynamic obstacles".
struct DynamicObstacle {
  Obstacle shape;  ///< circle: centre = first path point (or its x, y); polygon: its points
  /// [x mm, y mm, t s], t non-decreasing; circles only; empty = does not move.
  std::vector<std::array<double, 3>> path;
  bool loop = false;  ///< the path repeats with period t_last - t_first
  double appear = -std::numeric_limits<double>::infinity();  ///< present from this t on ...
  double vanish = std::numeric_limits<double>::infinity();   ///< ... until (excluding) this t
  std::string name;                                          ///< optional, for messages

  /// Where the obstacle is at time t: piecewise linear in time along the path,
  /// at the first point before the first t and at the last after the last t
  /// (with `loop`: repeated); nullopt outside [appear, vanish).
  [[nodiscard]] std::optional<Obstacle> at(double t) const;
};

/// Distance (mm) from p to an obstacle's physical outline; 0 inside it.
double obstacle_distance(const Obstacle& o, Vec2 p);

/// A circle holding the whole obstacle, for cheap "too far to matter" tests.
struct BoundingCircle {
  Vec2 centre;
  double r = 0;
};
BoundingCircle bounding_circle(const Obstacle& o);

/// Distance (mm) from p to the nearest dynamic obstacle present at t; +inf
/// when none is there. For a disc of radius r subtract r (<= 0: contact).
double dynamic_obstacle_distance(const std::vector<DynamicObstacle>& obstacles, Vec2 p, double t);

/// One ultrasonic sensor of the kit on the RS485 bus.
struct SonarMount {
  std::uint8_t address = 0;  ///< bus address, 0x01..0xFF, unique
  Pose2 mount;               ///< vehicle frame, mm/rad: the sensor's origin and axis
  double fov = 0.5236;       ///< rad, full opening angle of the cone, in (0, pi)
  double range_min = 40;     ///< mm
  double range_max = 3000;   ///< mm
  /// Simulation only: from this t (s) on the sensor no longer answers on the bus.
  double fail_at = std::numeric_limits<double>::infinity();
};

/// The kit's four sensors (DIGEST 1): 0x11 right, 0x12 front, 0x13 left, 0x14 back.
std::vector<SonarMount> default_sonars();

struct Scene {
  std::string name;  ///< optional `name` key, else the file name
  Workspace workspace;
  double vehicle_radius = 0;  ///< mm, inflates every obstacle
  /// mm of clearance beyond the vehicle radius, from obstacles and from the
  /// workspace border; kDefaultSafetyMargin unless the scene sets it.
  double safety_margin = kDefaultSafetyMargin;
  bool safety_margin_set = false;  ///< the scene file has the key (else the default applies)
  std::vector<Obstacle> obstacles;
  /// Unknown to the planner; only the simulation sees them (and the vehicle
  /// through its sonars).
  std::vector<DynamicObstacle> dynamic_obstacles;
  std::vector<SonarMount> sonars = default_sonars();  ///< `sonars: []` = none
  Pose2 start, goal;
  Limits limits;  ///< `limits` key, defaults of the trajectory module when absent
  /// optional `blend_radius` key, mm; default full_speed_blend_radius(limits)
  double blend_radius = full_speed_blend_radius(Limits{});
  /// optional `blend_tolerance` key, mm; default safety_margin / 2
  double blend_tolerance = 0.5 * kDefaultSafetyMargin;
};

/// Parses a scene from YAML text; `origin` names the source in messages.
/// Refuses text longer than kMaxSceneBytes and lists beyond the counts above.
Result<Scene> parse_scene(const std::string& yaml_text, const std::string& origin = "scene");

/// Reads and parses a scene file. Refuses, before reading, what is not a
/// regular file (a directory, /dev/zero, a FIFO) or is larger than kMaxSceneBytes.
Result<Scene> load_scene(const std::string& path);

}  // namespace mecanum
