#include "api/state_json.hpp"

#include <cmath>

#include <fmt/format.h>

namespace mecanum::api {
namespace {

using nlohmann::json;

json pose(const Pose2& p) {
  return {{"x", p.x}, {"y", p.y}, {"phi", p.phi}};
}

json points(const std::vector<Vec2>& pts) {
  json a = json::array();
  for (const Vec2& p : pts) a.push_back({p.x, p.y});
  return a;
}

/// A finite number from a JSON value, or why not.
Result<double> number(const json& v, const std::string& field) {
  if (!v.is_number()) return Result<double>::fail(field + ": must be a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) return Result<double>::fail(field + ": must be a finite number");
  return Result<double>::ok(d);
}

}  // namespace

json to_json(const service::MissionInfo& m) {
  json via = points(m.via);
  return {{"id", m.id},
          {"status", service::mission_status_name(m.status)},
          {"end_reason", m.end_reason},
          {"goal", pose(m.goal)},
          {"via", via},
          {"progress", m.progress},
          {"eta_s", m.eta_s},
          {"started_t", m.started_t},
          {"ended_t", m.ended() ? json(m.ended_t) : json(nullptr)},
          {"replans", m.replans}};
}

json to_json(const service::ServiceState& s) {
  json errors = json::array();
  for (const auto& e : s.errors)
    errors.push_back(
        {{"code", service::fault_code_name(e.code)}, {"message", e.message}, {"t", e.t}});
  json events = json::array();
  for (const auto& e : s.events) events.push_back({{"seq", e.seq}, {"t", e.t}, {"text", e.text}});
  const auto& fw = s.firmware;
  json firmware = {{"state", fw.state},
                   {"link_ok", fw.link_ok},
                   {"last_reply_ms", fw.last_reply_ms},
                   {"version", fw.version}};
  if (fw.have_telemetry) {
    firmware["wheel_speeds"] = {fw.wheel_speed[0], fw.wheel_speed[1], fw.wheel_speed[2],
                                fw.wheel_speed[3]};
    firmware["odometry"] = pose(fw.odometry);
  }
  json j = {
      {"t", s.t},
      {"mode", service::mode_name(s.mode)},
      {"pose", pose(s.pose)},
      {"velocity", {{"vx", s.velocity.vx}, {"vy", s.velocity.vy}, {"omega", s.velocity.omega}}},
      {"reference", pose(s.reference)},
      {"speed", s.speed},
      {"tracking_error", s.tracking_error_mm},
      {"mission", s.mission ? to_json(*s.mission) : json(nullptr)},
      {"path", points(s.path)},
      {"trajectory", points(s.trajectory)},
      {"firmware", firmware},
      {"tracker",
       {{"ok", s.tracker.ok},
        {"age_ms", s.tracker.age_ms},
        {"accepted", s.tracker.accepted},
        {"rejected", s.tracker.rejected},
        {"dropouts", s.tracker.dropouts}}},
      {"errors", errors},
      {"events", events}};
  if (s.truth) j["truth"] = pose(*s.truth);
  return j;
}

Result<service::MissionRequest> parse_mission(const std::string& body) {
  using R = Result<service::MissionRequest>;
  const json j = json::parse(body, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return R::fail("body: not valid JSON");
  if (!j.is_object()) return R::fail("body: must be a JSON object");
  for (const auto& [k, v] : j.items())
    if (k != "goal" && k != "via") return R::fail(fmt::format("{}: unknown key", k));
  if (!j.contains("goal")) return R::fail("goal: missing");
  const json& g = j["goal"];
  if (!g.is_object()) return R::fail("goal: must be an object {\"x\", \"y\", \"phi\"}");
  for (const auto& [k, v] : g.items())
    if (k != "x" && k != "y" && k != "phi") return R::fail(fmt::format("goal.{}: unknown key", k));
  service::MissionRequest req;
  for (const char* k : {"x", "y", "phi"}) {
    const std::string field = std::string("goal.") + k;
    if (!g.contains(k)) return R::fail(field + ": missing");
    auto v = number(g[k], field);
    if (!v) return R::fail(v.error());
    (k[0] == 'x' ? req.goal.x : k[0] == 'y' ? req.goal.y : req.goal.phi) = *v;
  }
  if (j.contains("via")) {
    const json& via = j["via"];
    if (!via.is_array()) return R::fail("via: must be an array of [x, y]");
    if (via.size() > 32) return R::fail("via: at most 32 points");
    for (std::size_t i = 0; i < via.size(); ++i) {
      const std::string field = fmt::format("via[{}]", i);
      if (!via[i].is_array() || via[i].size() != 2) return R::fail(field + ": must be [x, y]");
      auto x = number(via[i][0], field + "[0]");
      if (!x) return R::fail(x.error());
      auto y = number(via[i][1], field + "[1]");
      if (!y) return R::fail(y.error());
      req.via.push_back({*x, *y});
    }
  }
  return R::ok(std::move(req));
}

}  // namespace mecanum::api
