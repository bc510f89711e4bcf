#pragma once
// JSON shapes of the HTTP API (docs/api.md) — the only place that knows them.

#include <string>

#include <nlohmann/json.hpp>

#include "core/result.hpp"
#include "service/engine.hpp"
#include "service/state.hpp"

namespace mecanum::api {

nlohmann::json to_json(const service::ServiceState& s);
nlohmann::json to_json(const service::MissionInfo& m);

/// A mission request from a JSON body: {"goal": {"x", "y", "phi"}, "via": [[x, y], ...]}.
/// Unknown keys, wrong types, missing or non-finite numbers are errors that
/// name the field ("goal.phi: must be a finite number").
Result<service::MissionRequest> parse_mission(const std::string& body);

/// Obstacles as the API shows them: {"type": "circle", "x", "y", "r"} or
/// {"type": "polygon", "points": [[x, y], ...]}.
nlohmann::json to_json(const Obstacle& o);
nlohmann::json to_json(const std::vector<Obstacle>& obstacles);
/// The whole set from a PUT /api/obstacles body: a JSON list of the shapes
/// above (or {"obstacles": [...]}). Shape errors name the field
/// ("obstacles[2].r: must be a number"); the geometry is the engine's to judge.
Result<std::vector<Obstacle>> parse_obstacles(const std::string& body);

/// GET /api/scene: what a console needs to draw the map.
nlohmann::json scene_json(const Scene& scene, const std::vector<Obstacle>& virtual_obstacles);
/// The scene file (docs/scene-format.md) with the virtual obstacles appended
/// as ordinary ones, named "virtual N": loads with load_scene().
std::string scene_yaml(const Scene& scene, const std::vector<Obstacle>& virtual_obstacles);

}  // namespace mecanum::api
