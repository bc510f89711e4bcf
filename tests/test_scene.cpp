#include <gtest/gtest.h>

#include "planning/scene.hpp"

using namespace mecanum;

namespace {

const char* kGood = R"(
workspace: {xmin: -2000, xmax: 2000, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles:
  - {type: circle, x: 0, y: 0, r: 150}
  - {type: polygon, points: [[-100, 500], [300, 500], [300, 700]]}
start: {x: -1500, y: -1000, phi: 0}
goal:  {x: 1500, y: 1000, phi: 1.57}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
safety_margin: 20
)";

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto p = s.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  return s.replace(p, from.size(), to);
}

}  // namespace

TEST(Scene, ParsesTheDocumentedExample) {
  const auto s = parse_scene(kGood, "example");
  ASSERT_TRUE(s) << s.error();
  EXPECT_EQ(s->workspace.xmin, -2000);
  EXPECT_EQ(s->vehicle_radius, 275);
  EXPECT_EQ(s->safety_margin, 20);
  ASSERT_EQ(s->obstacles.size(), 2u);
  EXPECT_EQ(std::get<CircleObstacle>(s->obstacles[0]).r, 150);
  EXPECT_EQ(std::get<PolygonObstacle>(s->obstacles[1]).points.size(), 3u);
  EXPECT_EQ(s->goal.phi, 1.57);
  EXPECT_EQ(s->limits.v, 200);
}

TEST(Scene, OptionalKeysDefault) {
  const auto s = parse_scene(R"(
workspace: {xmin: 0, xmax: 1, ymin: 0, ymax: 1}
vehicle_radius: 0
obstacles: []
start: {x: 0.1, y: 0.1}
goal: {x: 0.9, y: 0.9}
)");
  ASSERT_TRUE(s) << s.error();
  EXPECT_EQ(s->start.phi, 0.0);
  EXPECT_EQ(s->limits.a, Limits{}.a);
  // No safety_margin key: the measured default, and blends keep half of it.
  EXPECT_EQ(s->safety_margin, kDefaultSafetyMargin);
  EXPECT_FALSE(s->safety_margin_set);
  EXPECT_EQ(s->blend_tolerance, 0.5 * kDefaultSafetyMargin);
}

TEST(Scene, ExplicitZeroMarginStaysAllowed) {
  const auto s = parse_scene(replace(kGood, "safety_margin: 20", "safety_margin: 0"));
  ASSERT_TRUE(s) << s.error();
  EXPECT_EQ(s->safety_margin, 0.0);
  EXPECT_TRUE(s->safety_margin_set);
  EXPECT_EQ(s->blend_tolerance, 0.0);
  const auto t = parse_scene(kGood);
  ASSERT_TRUE(t);
  EXPECT_TRUE(t->safety_margin_set);
}

TEST(Scene, RejectsBadScenesWithKeyPathAndReason) {
  struct Case {
    std::string text, expect;
  };
  const std::string g = kGood;
  const Case cases[] = {
      {replace(g, "vehicle_radius: 275\n", ""), "vehicle_radius: missing"},
      {replace(g, "vehicle_radius: 275", "vehicle_radius: -1"), "vehicle_radius: must be >= 0"},
      {replace(g, "vehicle_radius: 275", "vehicle_radius: big"),
       "vehicle_radius: must be a number"},
      {replace(g, "xmin: -2000", "xmin: 3000"), "workspace: xmin must be < xmax"},
      {replace(g, "ymax: 1500", "ymax: -1500"), "workspace: ymin must be < ymax"},
      {replace(g, "r: 150", "r: -5"), "obstacles[0].r: must be >= 0"},
      {replace(g, "type: circle", "type: blob"),
       "obstacles[0].type: must be 'circle' or 'polygon'"},
      {replace(g, "[[-100, 500], [300, 500], [300, 700]]", "[]"),
       "obstacles[1].points: needs at least 3 points"},
      {replace(g, "[[-100, 500], [300, 500], [300, 700]]", "[[0, 0], [1, 1], [2, 2]]"),
       "obstacles[1].points: has zero area"},
      {replace(g, "[[-100, 500], [300, 500], [300, 700]]", "[[0, 0], [4, 2], [4, 0], [0, 3]]"),
       "must be simple"},
      {replace(g, "[[-100, 500], [300, 500], [300, 700]]", "[[0, 0], [2], [2, 0]]"),
       "obstacles[1].points[1]: must be a pair"},
      {replace(g, "goal:  {x: 1500, y: 1000, phi: 1.57}", "goal: {x: 1500}"), "goal.y: missing"},
      {replace(g, "start: {x: -1500", "start: {z: 1, x: -1500"), "start.z: unknown key"},
      {replace(g, "limits: {v: 200", "limits: {v: 0"), "limits: velocity limit must be > 0"},
      {replace(g, "safety_margin: 20", "safety_margin: -2"), "safety_margin: must be >= 0"},
      {replace(g, "safety_margin: 20", "safty_margin: 2"), "safty_margin: unknown key"},
      {replace(g, "x: 0, y: 0, r: 150", "x: .nan, y: 0, r: 150"), "obstacles[0].x: must be finite"},
      {"workspace: [1, 2", "not valid YAML"},
      {"- 1\n- 2\n", "(top level): must be a mapping"},
  };
  for (const auto& c : cases) {
    const auto s = parse_scene(c.text, "s.yaml");
    ASSERT_FALSE(s) << "accepted a scene that should fail with: " << c.expect;
    EXPECT_NE(s.error().find(c.expect), std::string::npos)
        << s.error() << "\n  expected: " << c.expect;
    EXPECT_EQ(s.error().rfind("s.yaml:", 0), 0u) << s.error();
  }
}

TEST(Scene, MissingFileIsAnError) {
  const auto s = load_scene("/nonexistent/scene.yaml");
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find("cannot open"), std::string::npos);
}

TEST(Scene, ShippedScenesLoad) {
  for (const char* f :
       {"scenes/thesis-lab.yaml", "scenes/demo-hall.yaml", "scenes/warehouse.yaml",
        "scenes/corridor.yaml", "scenes/untuned-gap.yaml", "scenes/untuned-aisles.yaml",
        "scenes/untuned-pillars.yaml", "bench/scenes/ompl-lab.yaml",
        "bench/scenes/ompl-clutter.yaml", "bench/scenes/ompl-narrow.yaml"}) {
    const auto s = load_scene(std::string(MECANUM_SOURCE_DIR) + "/" + f);
    EXPECT_TRUE(s) << f << ": " << s.error();
  }
}
