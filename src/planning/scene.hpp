#pragma once
// Scene files: the world a job runs in (workspace, obstacles, start, goal,
// limits). Format: docs/scene-format.md. Loading validates every key and
// reports the key path and reason ("obstacles[2].r: must be >= 0").

#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "core/pose2.hpp"
#include "core/result.hpp"
#include "trajectory/limits.hpp"

namespace mecanum {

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
  double safety_margin = 0;   ///< mm of clearance beyond the inflation
  std::vector<Obstacle> obstacles;
  Pose2 start, goal;
  Limits limits;                 ///< `limits` key, defaults of the trajectory module when absent
  double blend_radius = 100.0;   ///< optional `blend_radius` key, mm
  double blend_tolerance = 0.0;  ///< optional `blend_tolerance` key, mm; default safety_margin / 2
};

/// Parses a scene from YAML text; `origin` names the source in messages.
Result<Scene> parse_scene(const std::string& yaml_text, const std::string& origin = "scene");

/// Reads and parses a scene file.
Result<Scene> load_scene(const std::string& path);

}  // namespace mecanum
