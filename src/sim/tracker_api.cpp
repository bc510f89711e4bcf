#include "sim/tracker_api.hpp"

#include <charconv>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace mecanum::sim {
namespace {

using nlohmann::json;

HttpReply json_reply(int status, const json& j) {
  return {status, "application/json", j.dump() + "\n"};
}
HttpReply error(int status, const std::string& what) {
  return json_reply(status, {{"error", what}});
}

bool parse_double(std::string_view s, double& out) {
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc{} && end == s.data() + s.size() && std::isfinite(out);
}

json marker_json(const Marker& m) {
  return {{"nr", m.nr}, {"x", m.x}, {"y", m.y}, {"r", m.r}};
}

struct Body {
  Marker large, small;
  double dist;
};

std::vector<Body> bodies(const std::vector<Marker>& markers) {
  // Every pair of markers closer than 200 mm is a candidate body; its origin
  // is the larger marker, its x axis points to the smaller one.
  std::vector<Body> out;
  for (std::size_t i = 0; i < markers.size(); ++i)
    for (std::size_t j = i + 1; j < markers.size(); ++j) {
      const double d = std::hypot(markers[j].x - markers[i].x, markers[j].y - markers[i].y);
      if (d > 200.0) continue;
      const bool i_large = markers[i].r >= markers[j].r;
      out.push_back({i_large ? markers[i] : markers[j], i_large ? markers[j] : markers[i], d});
    }
  return out;
}

}  // namespace

std::vector<Marker> visible_markers(const TrackerView& v) {
  std::vector<Marker> m{
      {1, -525, -350, 35}, {2, 525, -350, 20}, {3, 525, 350, 20}, {4, -525, 350, 20}};
  if (v.sample && v.sample->found) {
    const Pose2& b = v.sample->body;
    m.push_back({5, b.x, b.y, 15});
    m.push_back(
        {6, b.x + v.body_distance * std::cos(b.phi), b.y + v.body_distance * std::sin(b.phi), 10});
  }
  return m;
}

HttpReply tracker_request(const std::string& path, const std::string& query, TrackerView& v) {
  if (path == "/" || path == "/index.html") {
    return {
        200, "text/html",
        "<!doctype html><html><head><title>2dTracker (simulated)</title></head><body>"
        "<h1>2dTracker (mecanum simulation)</h1><ul>"
        "<li><a href=\"/cameras\">/cameras</a> found cameras</li>"
        "<li><a href=\"/image.png\">/image.png</a> camera image with tracking overlay</li>"
        "<li><a href=\"/data?homography=-2\">/data?homography=-2</a> stored calibration; -1 "
        "calibrates now</li>"
        "<li><a href=\"/data?markers\">/data?markers</a> all markers {nr, x, y, r}</li>"
        "<li><a href=\"/data?bodies\">/data?bodies</a> all marker pairs {dist, marker1, "
        "marker2}</li>"
        "<li>/data?body=DIST, /data?body=DIST$TOL the body closest to DIST (mm) {x, y, phi}</li>"
        "</ul></body></html>\n"};
  }
  if (path == "/cameras") {
    return json_reply(200, {{"cameras", json::array({{{"id", 0},
                                                      {"model", "OptiTrack S250e (simulated)"},
                                                      {"resolution", {832, 832}},
                                                      {"fps", 100}}})}});
  }
  if (path != "/data") return error(404, "unknown path " + path + " (see /index.html)");
  const auto eq = query.find('=');
  const std::string key = query.substr(0, eq),
                    value = eq == std::string::npos ? "" : query.substr(eq + 1);
  const auto markers = visible_markers(v);
  if (key == "markers") {
    json list = json::array();
    for (const auto& m : markers) list.push_back(marker_json(m));
    return json_reply(200, {{"t", v.t}, {"markers", list}});
  }
  if (key == "bodies") {
    json list = json::array();
    for (const auto& b : bodies(markers))
      list.push_back(
          {{"dist", b.dist}, {"marker1", marker_json(b.large)}, {"marker2", marker_json(b.small)}});
    return json_reply(200, {{"t", v.t}, {"bodies", list}});
  }
  if (key == "homography") {
    double mode = 0;
    if (!parse_double(value, mode) || (mode != -1 && mode != -2))
      return error(400, "homography must be -1 (calibrate now) or -2 (use the stored calibration)");
    v.calibrated = true;
    const json identity = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    return json_reply(200, {{"homography", identity},
                            {"calibrated", true},
                            {"markers_used", 4},
                            {"mode", mode == -1 ? "calibrated now" : "stored"}});
  }
  if (key == "body") {
    const auto dollar = value.find('$');
    double want = 0, tol = std::numeric_limits<double>::infinity();
    if (!parse_double(std::string_view(value).substr(0, dollar), want) || want <= 0 ||
        (dollar != std::string::npos &&
         (!parse_double(std::string_view(value).substr(dollar + 1), tol) || tol < 0)))
      return error(400, "body needs DIST or DIST$TOL in mm, e.g. body=53 or body=53$5");
    const Body* best = nullptr;
    const auto all = bodies(markers);
    for (const auto& b : all)
      if (!best || std::abs(b.dist - want) < std::abs(best->dist - want)) best = &b;
    if (!best || std::abs(best->dist - want) > tol)
      return error(404, fmt::format("no body with marker distance {} mm{}", want,
                                    std::isfinite(tol) ? fmt::format(" +- {} mm", tol) : ""));
    const double phi = std::atan2(best->small.y - best->large.y, best->small.x - best->large.x);
    return json_reply(200, {{"t", v.t},
                            {"x", best->large.x},
                            {"y", best->large.y},
                            {"phi", phi},
                            {"dist", best->dist}});
  }
  return error(400, "unknown query '" + query + "' (markers, bodies, homography=..., body=...)");
}

}  // namespace mecanum::sim
