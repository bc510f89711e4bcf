#include "api/state_json.hpp"

#include <algorithm>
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

/// SONAR-INTERFACES section 4: the sonars, the obstacle layer, the fields, the safety state.
void add_safety(json& j, const service::SafetyInfo& s) {
  json sonars = json::array();
  for (const auto& o : s.sonars)
    sonars.push_back({{"address", o.address},
                      {"pose", pose(o.pose)},
                      {"fov", o.fov},
                      {"range_min", o.range_min},
                      {"range_max", o.range_max},
                      {"range", o.range ? json(*o.range) : json(nullptr)},
                      {"status", o.status},
                      {"age_ms", std::lround(std::min(o.age_ms, 65535.0))}});
  j["sonars"] = sonars;
  j["detected_obstacles"] = points(s.detected);
  j["fields"] = {{"protective", points(s.protective)}, {"warning", points(s.warning)}};
  j["safety"] = {{"state", service::safety_mode_name(s.mode)},
                 {"speed_limit", s.speed_limit},
                 {"reason", s.reason},
                 {"protection", s.protection},
                 {"protective_stops", s.protective_stops},
                 {"slowdowns", s.slowdowns},
                 {"replans", s.replans},
                 {"blocked_s", s.blocked_s}};
}

}  // namespace

json to_json(const service::MissionInfo& m) {
  json via = points(m.via);
  return {
      {"id", m.id},
      {"status", service::mission_status_name(m.status)},
      {"end_reason", m.end_reason},
      {"goal", pose(m.goal)},
      {"via", via},
      {"progress", m.progress},
      {"eta_s", m.eta_s},
      {"started_t", m.started_t},
      {"ended_t", m.ended() ? json(m.ended_t) : json(nullptr)},
      {"replans", m.replans},
      {"planned_duration_s", m.planned_duration_s ? json(*m.planned_duration_s) : json(nullptr)},
      {"blocked_s", m.blocked_s},
      {"docking",
       {{"phase", m.docking},
        {"position_tolerance_mm", m.position_tolerance_mm},
        {"heading_tolerance_rad", m.heading_tolerance_rad},
        {"bound_mm", m.docking.empty() ? json(nullptr) : json(m.docking_bound_mm)},
        {"bound_rad", m.docking.empty() ? json(nullptr) : json(m.docking_bound_rad)},
        {"samples", m.docking_samples},
        {"corrections", m.docking_moves}}}};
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
  j["virtual_obstacles"] = s.virtual_obstacles ? to_json(*s.virtual_obstacles) : json::array();
  add_safety(j, s.safety);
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

json to_json(const Obstacle& o) {
  if (const auto* c = std::get_if<CircleObstacle>(&o))
    return {{"type", "circle"}, {"x", c->centre.x}, {"y", c->centre.y}, {"r", c->r}};
  return {{"type", "polygon"}, {"points", points(std::get<PolygonObstacle>(o).points)}};
}

json to_json(const std::vector<Obstacle>& obstacles) {
  json a = json::array();
  for (const auto& o : obstacles) a.push_back(to_json(o));
  return a;
}

Result<std::vector<Obstacle>> parse_obstacles(const std::string& body) {
  using R = Result<std::vector<Obstacle>>;
  json j = json::parse(body, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return R::fail("body: not valid JSON");
  if (j.is_object()) {
    for (const auto& [k, v] : j.items())
      if (k != "obstacles") return R::fail(fmt::format("{}: unknown key", k));
    if (!j.contains("obstacles")) return R::fail("obstacles: missing");
    j = json(j["obstacles"]);
  }
  if (!j.is_array()) return R::fail("obstacles: must be a list of obstacles");
  // The engine bounds the count; this bound only keeps parsing small.
  if (j.size() > service::MissionEngine::kMaxVirtualObstacles)
    return R::fail(fmt::format("obstacles: at most {} virtual obstacles",
                               service::MissionEngine::kMaxVirtualObstacles));
  std::vector<Obstacle> out;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string f = fmt::format("obstacles[{}]", i);
    const json& o = j[i];
    if (!o.is_object()) return R::fail(f + ": must be an object with a \"type\"");
    if (!o.contains("type") || !o["type"].is_string())
      return R::fail(f + ".type: must be \"circle\" or \"polygon\"");
    const std::string type = o["type"].get<std::string>();
    if (type == "circle") {
      for (const auto& [k, v] : o.items())
        if (k != "type" && k != "x" && k != "y" && k != "r")
          return R::fail(fmt::format("{}.{}: unknown key", f, k));
      CircleObstacle c;
      for (const char* k : {"x", "y", "r"}) {
        if (!o.contains(k)) return R::fail(fmt::format("{}.{}: missing", f, k));
        auto v = number(o[k], fmt::format("{}.{}", f, k));
        if (!v) return R::fail(v.error());
        (k[0] == 'x' ? c.centre.x : k[0] == 'y' ? c.centre.y : c.r) = *v;
      }
      out.emplace_back(c);
    } else if (type == "polygon") {
      for (const auto& [k, v] : o.items())
        if (k != "type" && k != "points") return R::fail(fmt::format("{}.{}: unknown key", f, k));
      if (!o.contains("points") || !o["points"].is_array())
        return R::fail(f + ".points: must be a list of [x, y]");
      const json& pts = o["points"];
      if (pts.size() < 3 || pts.size() > service::MissionEngine::kMaxPolygonPoints)
        return R::fail(fmt::format("{}.points: must have 3 to {} points", f,
                                   service::MissionEngine::kMaxPolygonPoints));
      PolygonObstacle p;
      for (std::size_t k = 0; k < pts.size(); ++k) {
        const std::string pf = fmt::format("{}.points[{}]", f, k);
        if (!pts[k].is_array() || pts[k].size() != 2) return R::fail(pf + ": must be [x, y]");
        auto x = number(pts[k][0], pf + "[0]");
        if (!x) return R::fail(x.error());
        auto y = number(pts[k][1], pf + "[1]");
        if (!y) return R::fail(y.error());
        p.points.push_back({*x, *y});
      }
      out.emplace_back(std::move(p));
    } else {
      return R::fail(f + ".type: must be \"circle\" or \"polygon\"");
    }
  }
  return R::ok(std::move(out));
}

json scene_json(const Scene& scene, const std::vector<Obstacle>& virtual_obstacles) {
  const auto& w = scene.workspace;
  const auto& l = scene.limits;
  return {{"name", scene.name},
          {"workspace", {{"xmin", w.xmin}, {"xmax", w.xmax}, {"ymin", w.ymin}, {"ymax", w.ymax}}},
          {"vehicle_radius", scene.vehicle_radius},
          {"safety_margin", scene.safety_margin},
          {"obstacles", to_json(scene.obstacles)},
          {"virtual_obstacles", to_json(virtual_obstacles)},
          {"start", pose(scene.start)},
          {"goal", pose(scene.goal)},
          {"limits",
           {{"v", l.v}, {"a", l.a}, {"omega", l.omega}, {"alpha", l.alpha}, {"jerk", l.jerk}}},
          {"blend_radius", scene.blend_radius}};
}

std::string scene_yaml(const Scene& scene, const std::vector<Obstacle>& virtual_obstacles) {
  // Numbers with up to 17 significant digits: what is read back is what was written.
  auto num = [](double v) { return fmt::format("{}", v); };
  auto obstacle = [&](const Obstacle& o, const std::string& name) {
    std::string n = name.empty() ? "" : fmt::format(", name: \"{}\"", name);
    if (const auto* c = std::get_if<CircleObstacle>(&o))
      return fmt::format("  - {{type: circle, x: {}, y: {}, r: {}{}}}\n", num(c->centre.x),
                         num(c->centre.y), num(c->r), n);
    std::string pts;
    for (const Vec2& p : std::get<PolygonObstacle>(o).points)
      pts += fmt::format("{}[{}, {}]", pts.empty() ? "" : ", ", num(p.x), num(p.y));
    return fmt::format("  - {{type: polygon, points: [{}]{}}}\n", pts, n);
  };
  const auto& w = scene.workspace;
  const auto& l = scene.limits;
  std::string y =
      "# Written by mecanum serve (save scene): the scene with the console's virtual\n"
      "# obstacles appended as ordinary ones.\n";
  std::string name;
  for (char c : scene.name)
    if (c != '"' && c != '\\' && static_cast<unsigned char>(c) >= 0x20) name += c;
  y += fmt::format("name: \"{}\"\n", name);
  y += fmt::format("workspace: {{xmin: {}, xmax: {}, ymin: {}, ymax: {}}}\n", num(w.xmin),
                   num(w.xmax), num(w.ymin), num(w.ymax));
  y += fmt::format("vehicle_radius: {}\nsafety_margin: {}\n", num(scene.vehicle_radius),
                   num(scene.safety_margin));
  y += "obstacles:\n";
  if (scene.obstacles.empty() && virtual_obstacles.empty()) y.back() = ' ', y += "[]\n";
  for (const auto& o : scene.obstacles) y += obstacle(o, "");
  for (std::size_t i = 0; i < virtual_obstacles.size(); ++i)
    y += obstacle(virtual_obstacles[i], fmt::format("virtual {}", i + 1));
  y += fmt::format("start: {{x: {}, y: {}, phi: {}}}\n", num(scene.start.x), num(scene.start.y),
                   num(scene.start.phi));
  y += fmt::format("goal: {{x: {}, y: {}, phi: {}}}\n", num(scene.goal.x), num(scene.goal.y),
                   num(scene.goal.phi));
  y += fmt::format("limits: {{v: {}, a: {}, omega: {}, alpha: {}, jerk: {}}}\n", num(l.v), num(l.a),
                   num(l.omega), num(l.alpha), num(l.jerk));
  y += fmt::format("blend_radius: {}\nblend_tolerance: {}\n", num(scene.blend_radius),
                   num(scene.blend_tolerance));
  return y;
}

}  // namespace mecanum::api
