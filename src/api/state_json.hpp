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

}  // namespace mecanum::api
