#include "planning/scene.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include <fmt/format.h>

#include "core/units.hpp"

namespace mecanum {
namespace {

/// Thrown inside the parser with the key path; caught at the top.
struct SceneError {
  std::string path, reason;
};

[[noreturn]] void fail(const std::string& path, const std::string& reason) {
  throw SceneError{path, reason};
}

std::string join(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

YAML::Node require(const YAML::Node& map, const std::string& parent, const std::string& key) {
  const YAML::Node n = map[key];
  if (!n) fail(join(parent, key), "missing");
  return n;
}

double number(const YAML::Node& n, const std::string& path) {
  if (!n.IsScalar()) fail(path, "must be a number");
  double v = 0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    fail(path, fmt::format("must be a number, got '{}'", n.Scalar()));
  }
  if (!std::isfinite(v)) fail(path, "must be finite");
  return v;
}

double number_key(const YAML::Node& map, const std::string& parent, const std::string& key) {
  return number(require(map, parent, key), join(parent, key));
}

double optional_number(const YAML::Node& map, const std::string& parent, const std::string& key,
                       double fallback) {
  return map[key] ? number(map[key], join(parent, key)) : fallback;
}

void require_map(const YAML::Node& n, const std::string& path) {
  if (!n.IsMap()) fail(path.empty() ? "(top level)" : path, "must be a mapping {key: value}");
}

/// Rejects keys not in `known` (typos would otherwise be silently ignored).
void only_keys(const YAML::Node& map, const std::string& parent, std::set<std::string> known) {
  for (const auto& kv : map) {
    const std::string k = kv.first.as<std::string>();
    if (!known.count(k)) fail(join(parent, k), "unknown key");
  }
}

Pose2 pose(const YAML::Node& map, const std::string& path) {
  require_map(map, path);
  only_keys(map, path, {"x", "y", "phi"});
  return {number_key(map, path, "x"), number_key(map, path, "y"),
          optional_number(map, path, "phi", 0.0)};
}

/// Twice the signed area; > 0 counter-clockwise.
double signed_area2(const std::vector<Vec2>& p) {
  double a = 0;
  for (std::size_t i = 0; i < p.size(); ++i) a += p[i].cross(p[(i + 1) % p.size()]);
  return a;
}

bool segments_cross(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  const double d1 = (b - a).cross(c - a), d2 = (b - a).cross(d - a);
  const double d3 = (d - c).cross(a - c), d4 = (d - c).cross(b - c);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0)) && d1 != 0 && d2 != 0 && d3 != 0 &&
         d4 != 0;
}

PolygonObstacle polygon(const YAML::Node& n, const std::string& path) {
  const YAML::Node pts = require(n, path, "points");
  const std::string pp = join(path, "points");
  if (!pts.IsSequence()) fail(pp, "must be a list of [x, y] pairs");
  // Before looking at a single point: the simplicity check below is quadratic.
  if (pts.size() > kMaxPolygonPoints)
    fail(pp, fmt::format("has {} points, at most {} allowed", pts.size(), kMaxPolygonPoints));
  PolygonObstacle poly;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const std::string ip = fmt::format("{}[{}]", pp, i);
    if (!pts[i].IsSequence() || pts[i].size() != 2) fail(ip, "must be a pair [x, y]");
    poly.points.push_back({number(pts[i][0], ip + "[0]"), number(pts[i][1], ip + "[1]")});
  }
  if (poly.points.size() < 3)
    fail(pp, fmt::format("needs at least 3 points, has {}", poly.points.size()));
  if (std::abs(signed_area2(poly.points)) < 1e-9) fail(pp, "has zero area");
  const std::size_t m = poly.points.size();
  for (std::size_t i = 0; i < m; ++i) {
    if ((poly.points[i] - poly.points[(i + 1) % m]).norm() < 1e-9)
      fail(fmt::format("{}[{}]", pp, (i + 1) % m), "repeats the previous point");
    for (std::size_t j = i + 2; j < m; ++j) {
      if (i == 0 && j == m - 1) continue;  // adjacent through the closing edge
      if (segments_cross(poly.points[i], poly.points[(i + 1) % m], poly.points[j],
                         poly.points[(j + 1) % m]))
        fail(pp, fmt::format("edges {} and {} cross: the polygon must be simple", i, j));
    }
  }
  return poly;
}

/// A list key that may be absent (nullopt), null or `[]` (empty), else must be a sequence.
std::optional<YAML::Node> optional_list(const YAML::Node& root, const std::string& key) {
  const YAML::Node n = root[key];
  if (!n) return std::nullopt;
  if (!n.IsSequence() && !n.IsNull()) fail(key, "must be a list");
  return n;
}

/// `appear` / `vanish`: present in [appear, vanish).
void presence(const YAML::Node& o, const std::string& p, DynamicObstacle& d) {
  d.appear = optional_number(o, p, "appear", d.appear);
  d.vanish = optional_number(o, p, "vanish", d.vanish);
  if (!(d.appear < d.vanish)) fail(p + ".vanish", fmt::format("must be > appear ({} s)", d.appear));
}

/// [[x, y, t], ...]: times non-decreasing; a loop needs a period > 0.
std::vector<std::array<double, 3>> timed_path(const YAML::Node& n, const std::string& pp,
                                              bool loop) {
  if (!n.IsSequence() || n.size() == 0) fail(pp, "must be a non-empty list of [x, y, t]");
  if (n.size() > kMaxPathPoints)
    fail(pp, fmt::format("has {} points, at most {} allowed", n.size(), kMaxPathPoints));
  std::vector<std::array<double, 3>> path;
  path.reserve(n.size());
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string ip = fmt::format("{}[{}]", pp, i);
    if (!n[i].IsSequence() || n[i].size() != 3) fail(ip, "must be a triple [x, y, t]");
    path.push_back(
        {number(n[i][0], ip + "[0]"), number(n[i][1], ip + "[1]"), number(n[i][2], ip + "[2]")});
    if (i > 0 && path[i][2] < path[i - 1][2])
      fail(ip + "[2]", fmt::format("time {} s is before the previous point's {} s", path[i][2],
                                   path[i - 1][2]));
  }
  if (loop && (path.size() < 2 || !(path.back()[2] > path.front()[2])))
    fail(pp, "a loop needs at least 2 points and a last t greater than the first");
  return path;
}

DynamicObstacle dynamic_obstacle(const YAML::Node& o, const std::string& p) {
  require_map(o, p);
  const YAML::Node type = require(o, p, "type");
  const std::string t = type.IsScalar() ? type.Scalar() : "";
  DynamicObstacle d;
  if (o["name"]) d.name = o["name"].as<std::string>();
  if (t == "circle") {
    only_keys(o, p, {"type", "r", "x", "y", "path", "loop", "appear", "vanish", "name"});
    CircleObstacle c;
    c.r = number_key(o, p, "r");
    if (c.r < 0) fail(p + ".r", "must be >= 0 mm");
    if (o["loop"]) {
      try {
        d.loop = o["loop"].as<bool>();
      } catch (const YAML::Exception&) {
        fail(p + ".loop", "must be true or false");
      }
    }
    const bool has_xy = o["x"] || o["y"];
    if (o["path"]) {
      if (has_xy) fail(p, "give either x, y (standing) or path (moving), not both");
      d.path = timed_path(o["path"], p + ".path", d.loop);
      c.centre = {d.path.front()[0], d.path.front()[1]};
    } else {
      if (d.loop) fail(p + ".loop", "needs a path");
      c.centre = {number_key(o, p, "x"), number_key(o, p, "y")};
    }
    d.shape = c;
  } else if (t == "polygon") {
    only_keys(o, p, {"type", "points", "appear", "vanish", "name"});
    d.shape = polygon(o, p);
  } else {
    fail(p + ".type", fmt::format("must be 'circle' or 'polygon', got '{}'", t));
  }
  presence(o, p, d);
  return d;
}

SonarMount sonar(const YAML::Node& n, const std::string& p) {
  require_map(n, p);
  only_keys(n, p, {"address", "x", "y", "phi", "fov", "range_min", "range_max", "fail_at"});
  SonarMount m;
  const YAML::Node a = require(n, p, "address");
  long long address = 0;
  try {
    address = a.as<long long>();  // yaml-cpp reads 0x11 as hex
  } catch (const YAML::Exception&) {
    fail(p + ".address", "must be an integer bus address, e.g. 0x11");
  }
  if (address < 0x01 || address > 0xFF) fail(p + ".address", "must be in 0x01..0xFF");
  m.address = static_cast<std::uint8_t>(address);
  m.mount = {number_key(n, p, "x"), number_key(n, p, "y"), optional_number(n, p, "phi", 0.0)};
  m.fov = optional_number(n, p, "fov", m.fov);
  if (!(m.fov > 0 && m.fov < kPi))
    fail(p + ".fov", "must be in (0, pi) rad (the full opening angle)");
  m.range_min = optional_number(n, p, "range_min", m.range_min);
  m.range_max = optional_number(n, p, "range_max", m.range_max);
  if (m.range_min < 0) fail(p + ".range_min", "must be >= 0 mm");
  if (!(m.range_min < m.range_max)) fail(p + ".range_max", "must be > range_min");
  m.fail_at = optional_number(n, p, "fail_at", m.fail_at);
  return m;
}

Scene parse(const YAML::Node& root) {
  require_map(root, "");
  only_keys(root, "",
            {"name", "description", "workspace", "vehicle_radius", "obstacles", "start", "goal",
             "limits", "safety_margin", "blend_radius", "blend_tolerance", "tracker", "vehicle",
             "dynamic_obstacles", "sonars"});
  Scene s;
  if (root["name"]) s.name = root["name"].as<std::string>();
  const YAML::Node ws = require(root, "", "workspace");
  require_map(ws, "workspace");
  only_keys(ws, "workspace", {"xmin", "xmax", "ymin", "ymax"});
  s.workspace = {number_key(ws, "workspace", "xmin"), number_key(ws, "workspace", "xmax"),
                 number_key(ws, "workspace", "ymin"), number_key(ws, "workspace", "ymax")};
  if (!(s.workspace.xmin < s.workspace.xmax)) fail("workspace", "xmin must be < xmax");
  if (!(s.workspace.ymin < s.workspace.ymax)) fail("workspace", "ymin must be < ymax");

  s.vehicle_radius = number_key(root, "", "vehicle_radius");
  if (s.vehicle_radius < 0) fail("vehicle_radius", "must be >= 0 mm");
  // Absent: the measured default (scenes nobody tuned must not graze the
  // obstacles); an explicit 0 stays allowed, the plan then warns.
  s.safety_margin_set = static_cast<bool>(root["safety_margin"]);
  s.safety_margin = optional_number(root, "", "safety_margin", kDefaultSafetyMargin);
  if (s.safety_margin < 0) fail("safety_margin", "must be >= 0 mm");
  // Default: blends may leave the planned path by half the safety margin, so
  // the trajectory keeps at least half the margin from the inflated obstacles.
  s.blend_tolerance = optional_number(root, "", "blend_tolerance", 0.5 * s.safety_margin);
  if (s.blend_tolerance < 0) fail("blend_tolerance", "must be >= 0 mm");

  const YAML::Node obs = require(root, "", "obstacles");
  if (!obs.IsSequence() && !(obs.IsNull())) fail("obstacles", "must be a list");
  if (obs.IsSequence() && obs.size() > kMaxObstacles)
    fail("obstacles", fmt::format("has {} entries, at most {} allowed", obs.size(), kMaxObstacles));
  std::size_t vertices = 0;
  for (std::size_t i = 0; obs.IsSequence() && i < obs.size(); ++i) {
    const std::string p = fmt::format("obstacles[{}]", i);
    const YAML::Node o = obs[i];
    require_map(o, p);
    const YAML::Node type = require(o, p, "type");
    const std::string t = type.IsScalar() ? type.Scalar() : "";
    if (t == "circle") {
      only_keys(o, p, {"type", "x", "y", "r", "name"});
      CircleObstacle c{{number_key(o, p, "x"), number_key(o, p, "y")}, number_key(o, p, "r")};
      if (c.r < 0) fail(p + ".r", "must be >= 0 mm");
      s.obstacles.emplace_back(c);
    } else if (t == "polygon") {
      only_keys(o, p, {"type", "points", "name"});
      s.obstacles.emplace_back(polygon(o, p));
      vertices += std::get<PolygonObstacle>(s.obstacles.back()).points.size();
      if (vertices > kMaxSceneVertices)
        fail(p, fmt::format("the polygons have more than {} points in all", kMaxSceneVertices));
    } else {
      fail(p + ".type", fmt::format("must be 'circle' or 'polygon', got '{}'", t));
    }
  }
  if (const auto dyn = optional_list(root, "dynamic_obstacles"); dyn && dyn->IsSequence()) {
    if (dyn->size() > kMaxDynamicObstacles)
      fail("dynamic_obstacles",
           fmt::format("has {} entries, at most {} allowed", dyn->size(), kMaxDynamicObstacles));
    for (std::size_t i = 0; i < dyn->size(); ++i)
      s.dynamic_obstacles.push_back(
          dynamic_obstacle((*dyn)[i], fmt::format("dynamic_obstacles[{}]", i)));
  }
  if (const auto son = optional_list(root, "sonars")) {
    s.sonars.clear();
    // Addresses are unique bytes, so more than 255 entries cannot be valid.
    if (son->size() > 255) fail("sonars", fmt::format("has {} entries, at most 255", son->size()));
    for (std::size_t i = 0; son->IsSequence() && i < son->size(); ++i) {
      const std::string p = fmt::format("sonars[{}]", i);
      s.sonars.push_back(sonar((*son)[i], p));
      for (std::size_t j = 0; j < i; ++j)
        if (s.sonars[j].address == s.sonars[i].address)
          fail(p + ".address",
               fmt::format("0x{:02X} is already used by sonars[{}]", s.sonars[i].address, j));
    }
  }
  s.start = pose(require(root, "", "start"), "start");
  s.goal = pose(require(root, "", "goal"), "goal");
  if (const YAML::Node lim = root["limits"]) {
    require_map(lim, "limits");
    only_keys(lim, "limits", {"v", "a", "omega", "alpha", "jerk"});
    s.limits.v = optional_number(lim, "limits", "v", s.limits.v);
    s.limits.a = optional_number(lim, "limits", "a", s.limits.a);
    s.limits.omega = optional_number(lim, "limits", "omega", s.limits.omega);
    s.limits.alpha = optional_number(lim, "limits", "alpha", s.limits.alpha);
    s.limits.jerk = optional_number(lim, "limits", "jerk", s.limits.jerk);
    if (const std::string e = s.limits.validate(); !e.empty()) fail("limits", e);
    // Bounded to what a vehicle of this kind can mean (docs/scene-format.md): valid but
    // absurd limits made missions that never end (a = 1e-308 mm/s^2: a simulated run went
    // on for days of its clock and gigabytes of log).
    auto within = [&](const char* key, double x, double lo, double hi) {
      if (x < lo || x > hi)
        fail(std::string("limits.") + key,
             fmt::format("must be within [{}, {}] (got {})", lo, hi, x));
    };
    within("v", s.limits.v, 1.0, kMaxLimits.v);
    within("a", s.limits.a, 1.0, kMaxLimits.a);
    within("omega", s.limits.omega, 0.01, kMaxLimits.omega);
    within("alpha", s.limits.alpha, 0.01, kMaxLimits.alpha);
    if (s.limits.jerk > 0) within("jerk", s.limits.jerk, 1.0, kMaxLimits.jerk);
  }
  // After the limits: the default is the radius run at their full speed.
  s.blend_radius = optional_number(root, "", "blend_radius", full_speed_blend_radius(s.limits));
  if (s.blend_radius < 0) fail("blend_radius", "must be >= 0 mm");
  return s;
}

}  // namespace

std::vector<SonarMount> default_sonars() {
  return {{0x11, {0, -180, -kPi / 2}},
          {0x12, {200, 0, 0}},
          {0x13, {0, 180, kPi / 2}},
          {0x14, {-200, 0, kPi}}};
}

Result<Scene> parse_scene(const std::string& yaml_text, const std::string& origin) {
  using R = Result<Scene>;
  if (yaml_text.size() > kMaxSceneBytes)
    return R::fail(fmt::format("{}: larger than {} bytes: not a scene", origin, kMaxSceneBytes));
  try {
    Scene s = parse(YAML::Load(yaml_text));
    if (s.name.empty()) s.name = origin;
    return R::ok(std::move(s));
  } catch (const SceneError& e) {
    return R::fail(fmt::format("{}: {}: {}", origin, e.path, e.reason));
  } catch (const YAML::Exception& e) {
    return R::fail(fmt::format("{}: not valid YAML: {}", origin, e.what()));
  }
}

Result<Scene> load_scene(const std::string& path) {
  using R = Result<Scene>;
  // Checked before reading: /dev/zero or a FIFO would never end, a huge file would fill memory.
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status))
    return R::fail(fmt::format("cannot open scene file '{}'", path));
  if (!std::filesystem::is_regular_file(status))
    return R::fail(fmt::format("scene file '{}' is not a regular file", path));
  std::ifstream in(path, std::ios::binary);
  if (!in) return R::fail(fmt::format("cannot open scene file '{}'", path));
  // At most one byte more than allowed: tells a larger file (it may have grown since the check).
  std::string text(kMaxSceneBytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > kMaxSceneBytes)
    return R::fail(
        fmt::format("scene file '{}' is larger than {} bytes: not a scene", path, kMaxSceneBytes));
  std::string name = path;
  if (const auto slash = name.find_last_of('/'); slash != std::string::npos)
    name = name.substr(slash + 1);
  if (name.ends_with(".yaml")) name.resize(name.size() - 5);
  auto scene = parse_scene(text, path);
  if (!scene) return scene;
  Scene out = *scene;
  if (out.name == path) out.name = name;  // no `name` key: the file's stem
  return R::ok(std::move(out));
}

}  // namespace mecanum
