#pragma once
// The 2dTracker REST API (DIGEST 2) as pure functions of what the simulated
// camera sees: request path + query in, status + content type + body out.
// Shapes: docs/tracker-api.md. The HTTP transport is io/http_server.

#include <optional>
#include <string>
#include <vector>

#include "planning/scene.hpp"
#include "sim/tracker_model.hpp"

namespace mecanum::sim {

struct Marker {
  int nr;
  double x, y, r;  ///< mm; r is the marker's radius
};

/// What the tracker serves at one instant.
struct TrackerView {
  double t = 0;                         ///< s, simulated time of the frame
  std::optional<TrackerSample> sample;  ///< newest vehicle sample (none before the first)
  double body_distance = 53.0;          ///< mm, distance of the vehicle's marker pair
  bool calibrated = true;
};

/// The four calibration markers on their towers, then the vehicle's pair when visible.
std::vector<Marker> visible_markers(const TrackerView& view);

struct HttpReply {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
};

/// Answers GET `path` with raw query string `query` (e.g. "body=53$5").
/// `/image.png` is answered by the caller (it needs the scene renderer).
HttpReply tracker_request(const std::string& path, const std::string& query, TrackerView& view);

}  // namespace mecanum::sim
