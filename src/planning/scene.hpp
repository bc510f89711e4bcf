#pragma once
// Scene files: the world a job runs in (workspace, obstacles, start, goal,
// limits). Format: docs/scene-format.md. Loading validates every key and
// reports the key path and reason ("obstacles[2].r: must be >= 0").

#include <cstddef>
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

struct Scene {
  std::string name;  ///< optional `name` key, else the file name
  Workspace workspace;
  double vehicle_radius = 0;  ///< mm, inflates every obstacle
  /// mm of clearance beyond the vehicle radius, from obstacles and from the
  /// workspace border; kDefaultSafetyMargin unless the scene sets it.
  double safety_margin = kDefaultSafetyMargin;
  bool safety_margin_set = false;  ///< the scene file has the key (else the default applies)
  std::vector<Obstacle> obstacles;
  Pose2 start, goal;
  Limits limits;                ///< `limits` key, defaults of the trajectory module when absent
  double blend_radius = 100.0;  ///< optional `blend_radius` key, mm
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
