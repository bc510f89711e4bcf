#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "core/units.hpp"
#include "planning/scene.hpp"
#include "trajectory/trajectory.hpp"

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
  // No blend_radius key: the radius whose arc is run at the default 200 mm/s and 150 mm/s^2.
  EXPECT_NEAR(s->blend_radius, 200.0 * 200.0 / 150.0, 1e-9);
}

TEST(Scene, TheDefaultBlendRadiusFollowsTheScenesLimitsAndAKeyOverridesIt) {
  const std::string base = R"(
workspace: {xmin: 0, xmax: 1, ymin: 0, ymax: 1}
vehicle_radius: 0
obstacles: []
start: {x: 0.1, y: 0.1}
goal: {x: 0.9, y: 0.9}
)";
  const auto fast = parse_scene(base + "limits: {v: 300, a: 100}\n");
  ASSERT_TRUE(fast) << fast.error();
  EXPECT_NEAR(fast->blend_radius, 900.0, 1e-9);  // 300^2 / 100
  // Slow limits keep the old 100 mm: a smaller radius would not be faster.
  const auto slow = parse_scene(base + "limits: {v: 100, a: 200}\n");
  ASSERT_TRUE(slow) << slow.error();
  EXPECT_EQ(slow->blend_radius, 100.0);
  // The key is read whatever the order of the keys in the file.
  const auto set = parse_scene("blend_radius: 50\n" + base + "limits: {v: 300, a: 100}\n");
  ASSERT_TRUE(set) << set.error();
  EXPECT_EQ(set->blend_radius, 50.0);
  // A jerk limit: clothoid pairs reach twice an arc's curvature for the same footprint.
  const auto jerk = parse_scene(base + "limits: {v: 300, a: 100, jerk: 600}\n");
  ASSERT_TRUE(jerk) << jerk.error();
  EXPECT_NEAR(jerk->blend_radius, 1800.0, 1e-9);
  // The fastest, gentlest limits a scene may set: bounded at a kilometre (10^8 mm).
  const auto huge = parse_scene(base + "limits: {v: 10000, a: 1}\n");
  ASSERT_TRUE(huge) << huge.error();
  EXPECT_EQ(huge->blend_radius, 1e6);
  // Finite and positive but absurd limits are refused with the key (a mission at
  // a = 1e-308 mm/s^2 would never end).
  for (const char* bad :
       {"limits: {v: 1e200, a: 1e-200}\n", "limits: {a: 1e-308}\n", "limits: {omega: 1e9}\n",
        "limits: {alpha: 1e-9}\n", "limits: {jerk: 1e-3}\n"}) {
    const auto r = parse_scene(base + bad);
    ASSERT_FALSE(r) << bad;
    EXPECT_NE(r.error().find("limits."), std::string::npos) << r.error();
    EXPECT_NE(r.error().find("must be within"), std::string::npos) << r.error();
  }
}

// The physical point of the default: a detour that bends round an obstacle in many
// gentle corners (here 23 corners of 7.5 deg on a circle of 1000 mm) is driven at full
// speed, where 100 mm arcs held it at sqrt(a 100) = 122 mm/s; and no blend leaves its
// polyline by more than the scene's tolerance. With a jerk limit the clothoid pairs' jerk
// bound (j / sqrt(kappa'^2 + kappa^4))^(1/3) still holds them below v: here 137 mm/s at
// 600 mm/s^3, against 58 mm/s with 100 mm pairs.
TEST(Scene, AGentlyBendingDetourIsDrivenAtFullSpeedWithTheDefaultBlendRadius) {
  // The whole polyline: start, a half circle over the origin, goal.
  std::vector<Vec2> all{{-2000, 0}};
  for (int k = 0; k <= 24; ++k) {
    const double a = std::numbers::pi * (1.0 - k / 24.0);
    all.push_back({1000.0 * std::cos(a), 1000.0 * std::sin(a)});
  }
  all.push_back({2000, 0});
  for (const std::string limits : {"", "limits: {jerk: 600}\n"}) {
    const auto scene = parse_scene(R"(
workspace: {xmin: -3000, xmax: 3000, ymin: -3000, ymax: 3000}
vehicle_radius: 275
obstacles: []
start: {x: -2000, y: 0}
goal: {x: 2000, y: 0}
)" + limits);
    ASSERT_TRUE(scene) << scene.error();
    struct Bend {
      double slowest = 1e9;  ///< mm/s, on the bend (y > 300 mm)
      double farthest = 0;   ///< mm off the polyline, anywhere
    };
    auto drive = [&](double radius) {
      TrajectoryRequest req{
          scene->start, {all.begin() + 1, all.end() - 1}, scene->goal, scene->limits};
      req.blend_radius = radius;
      req.blend_tolerance = scene->blend_tolerance;
      auto traj = plan_trajectory(req);
      EXPECT_TRUE(traj) << traj.error();
      Bend b;
      if (!traj) return Bend{0.0, 1e9};
      for (int k = 0; k <= 4000; ++k) {
        const TrajectoryState st = traj->at(traj->duration() * k / 4000);
        const Vec2 p = st.pose.position();
        // Off the polyline: the distance to its nearest segment.
        double off = 1e9;
        for (std::size_t i = 0; i + 1 < all.size(); ++i) {
          const Vec2 d = all[i + 1] - all[i];
          const double u = std::clamp((p - all[i]).dot(d) / d.dot(d), 0.0, 1.0);
          off = std::min(off, (p - (all[i] + d * u)).norm());
        }
        b.farthest = std::max(b.farthest, off);
        if (p.y > 300.0) b.slowest = std::min(b.slowest, st.velocity.linear().norm());
      }
      return b;
    };
    const Bend wide = drive(scene->blend_radius), narrow = drive(100.0);
    EXPECT_LT(narrow.slowest, 1.01 * std::sqrt(scene->limits.a * 100.0)) << limits;
    if (scene->limits.jerk > 0) {
      EXPECT_GT(wide.slowest, 2.0 * narrow.slowest) << limits;
    } else {
      EXPECT_GT(wide.slowest, 0.99 * scene->limits.v);
    }
    EXPECT_LE(wide.farthest, scene->blend_tolerance + 1e-6) << limits;
  }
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
  // And every scene of the dynamic sweeps and the tests' own (the holdout ones are swept
  // only locally: a typo there would otherwise go unnoticed until then).
  int n = 0;
  for (const char* dir : {"scenes/dynamic", "tests/scenes", "tests/scenes/dynamic-holdout"})
    for (const auto& e :
         std::filesystem::directory_iterator(std::string(MECANUM_SOURCE_DIR) + "/" + dir))
      if (e.path().extension() == ".yaml") {
        const auto s = load_scene(e.path().string());
        EXPECT_TRUE(s) << e.path() << ": " << s.error();
        ++n;
      }
  EXPECT_GE(n, 30);
}

// ---- dynamic obstacles and sonars (docs/scene-format.md "Dynamic obstacles", "Sonars") ----

namespace {

const char* kDynamic = R"(
workspace: {xmin: -2000, xmax: 2000, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles: []
dynamic_obstacles:
  - {type: circle, r: 150, path: [[0, 0, 0], [1000, 0, 10], [1000, 500, 15]], name: person}
  - {type: polygon, points: [[500, -100], [700, -100], [700, 100], [500, 100]], appear: 5.0, vanish: 20.0}
  - {type: circle, r: 50, path: [[0, 0, 2], [100, 0, 4], [0, 0, 6]], loop: true}
  - {type: circle, r: 80, x: -300, y: 400, appear: 1}
  - {type: circle, r: 10, path: [[0, 0, 0], [100, 0, 1], [200, 0, 1], [300, 0, 2]]}
sonars:
  - {address: 0x21, x: 200, y: 0, phi: 0.1, fov: 0.4, range_min: 30, range_max: 2500, fail_at: 12.5}
  - {address: 34, x: -200, y: 0, phi: 3.14159}
start: {x: -1500, y: -1000}
goal:  {x: 1500, y: 1000}
)";

Vec2 centre_at(const DynamicObstacle& d, double t) {
  const auto o = d.at(t);
  EXPECT_TRUE(o.has_value()) << "absent at t = " << t;
  return o ? std::get<CircleObstacle>(*o).centre : Vec2{NAN, NAN};
}

void expect_at(const DynamicObstacle& d, double t, Vec2 want) {
  const Vec2 c = centre_at(d, t);
  EXPECT_NEAR(c.x, want.x, 1e-9) << "t = " << t;
  EXPECT_NEAR(c.y, want.y, 1e-9) << "t = " << t;
}

}  // namespace

TEST(SceneDynamic, ParsesObstaclesAndSonars) {
  const auto s = parse_scene(kDynamic);
  ASSERT_TRUE(s) << s.error();
  ASSERT_EQ(s->dynamic_obstacles.size(), 5u);
  EXPECT_TRUE(s->obstacles.empty());  // the planner never sees dynamic obstacles
  const auto& person = s->dynamic_obstacles[0];
  EXPECT_EQ(person.name, "person");
  EXPECT_EQ(std::get<CircleObstacle>(person.shape).r, 150);
  EXPECT_EQ(std::get<CircleObstacle>(person.shape).centre, (Vec2{0, 0}));  // the first point
  EXPECT_EQ(person.path.size(), 3u);
  EXPECT_FALSE(person.loop);
  EXPECT_EQ(person.appear, -std::numeric_limits<double>::infinity());
  EXPECT_EQ(person.vanish, std::numeric_limits<double>::infinity());
  EXPECT_EQ(std::get<PolygonObstacle>(s->dynamic_obstacles[1].shape).points.size(), 4u);
  EXPECT_EQ(s->dynamic_obstacles[1].appear, 5.0);
  EXPECT_EQ(s->dynamic_obstacles[1].vanish, 20.0);
  EXPECT_TRUE(s->dynamic_obstacles[2].loop);
  EXPECT_TRUE(s->dynamic_obstacles[3].path.empty());
  EXPECT_EQ(std::get<CircleObstacle>(s->dynamic_obstacles[3].shape).centre, (Vec2{-300, 400}));
  ASSERT_EQ(s->sonars.size(), 2u);
  EXPECT_EQ(s->sonars[0].address, 0x21);  // hex
  EXPECT_EQ(s->sonars[0].mount, (Pose2{200, 0, 0.1}));
  EXPECT_EQ(s->sonars[0].fov, 0.4);
  EXPECT_EQ(s->sonars[0].range_min, 30);
  EXPECT_EQ(s->sonars[0].range_max, 2500);
  EXPECT_EQ(s->sonars[0].fail_at, 12.5);
  EXPECT_EQ(s->sonars[1].address, 34);  // decimal
  EXPECT_NEAR(s->sonars[1].fov, 30 * kPi / 180, 1e-4);
  EXPECT_EQ(s->sonars[1].range_min, 40);
  EXPECT_EQ(s->sonars[1].range_max, 3000);
  EXPECT_EQ(s->sonars[1].fail_at, std::numeric_limits<double>::infinity());
}

TEST(SceneDynamic, DefaultsAreTheKitsFourSonarsAndNoDynamicObstacles) {
  const auto s = parse_scene(kGood);
  ASSERT_TRUE(s) << s.error();
  EXPECT_TRUE(s->dynamic_obstacles.empty());
  ASSERT_EQ(s->sonars.size(), 4u);
  const std::uint8_t addr[] = {0x11, 0x12, 0x13, 0x14};
  const Pose2 mount[] = {{0, -180, -kPi / 2}, {200, 0, 0}, {0, 180, kPi / 2}, {-200, 0, kPi}};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(s->sonars[i].address, addr[i]);
    EXPECT_NEAR(s->sonars[i].mount.x, mount[i].x, 1e-12);
    EXPECT_NEAR(s->sonars[i].mount.y, mount[i].y, 1e-12);
    EXPECT_NEAR(s->sonars[i].mount.phi, mount[i].phi, 1e-12);
    EXPECT_NEAR(s->sonars[i].fov, 0.5236, 1e-12);  // 30 degrees
    EXPECT_EQ(s->sonars[i].range_min, 40);
    EXPECT_EQ(s->sonars[i].range_max, 3000);
  }
  const auto none = parse_scene(std::string(kGood) + "sonars: []\n");
  ASSERT_TRUE(none) << none.error();
  EXPECT_TRUE(none->sonars.empty());
}

TEST(SceneDynamic, PositionIsPiecewiseLinearInTimeAndClampedAtTheEnds) {
  const auto s = parse_scene(kDynamic);
  ASSERT_TRUE(s) << s.error();
  const auto& person = s->dynamic_obstacles[0];  // (0,0)@0 -> (1000,0)@10 -> (1000,500)@15
  expect_at(person, -3.0, {0, 0});               // before the first t: at the first point
  expect_at(person, 0.0, {0, 0});
  expect_at(person, 5.0, {500, 0});      // half way along the first leg
  expect_at(person, 10.0, {1000, 0});    // at a path point
  expect_at(person, 12.5, {1000, 250});  // half way along the second leg
  expect_at(person, 15.0, {1000, 500});
  expect_at(person, 1e6, {1000, 500});  // after the last t: at the last point
  EXPECT_EQ(std::get<CircleObstacle>(*person.at(5.0)).r, 150);

  // Equal times are an instant jump: from that time on the later point holds.
  const auto& jump = s->dynamic_obstacles[4];  // (0)@0 (100)@1 (200)@1 (300)@2
  expect_at(jump, 0.5, {50, 0});
  expect_at(jump, 1.0, {200, 0});
  expect_at(jump, 1.5, {250, 0});
}

TEST(SceneDynamic, LoopRepeatsWithThePeriodOfItsPath) {
  const auto s = parse_scene(kDynamic);
  ASSERT_TRUE(s) << s.error();
  const auto& d = s->dynamic_obstacles[2];  // (0,0)@2 -> (100,0)@4 -> (0,0)@6, period 4 s
  expect_at(d, 0.0, {0, 0});                // before the first t: the first point, also in a loop
  expect_at(d, 3.0, {50, 0});
  expect_at(d, 4.0, {100, 0});
  expect_at(d, 5.5, {25, 0});
  expect_at(d, 7.0, {50, 0});    // 7 = 3 + one period
  expect_at(d, 8.5, {75, 0});    // 8.5 = 4.5 + one period
  expect_at(d, 10.0, {0, 0});    // two periods after the start
  expect_at(d, 403.0, {50, 0});  // 100 periods later
}

TEST(SceneDynamic, AppearAndVanishBoundWhenTheObstacleIsThere) {
  const auto s = parse_scene(kDynamic);
  ASSERT_TRUE(s) << s.error();
  const auto& box = s->dynamic_obstacles[1];  // [5, 20)
  EXPECT_FALSE(box.at(0.0));
  EXPECT_FALSE(box.at(4.999));
  EXPECT_TRUE(box.at(5.0));
  EXPECT_TRUE(box.at(19.999));
  EXPECT_FALSE(box.at(20.0));
  EXPECT_FALSE(box.at(1e9));
  const auto& standing = s->dynamic_obstacles[3];  // from t = 1 on, forever
  EXPECT_FALSE(standing.at(0.5));
  expect_at(standing, 1.0, {-300, 400});
  expect_at(standing, 1e9, {-300, 400});
}

TEST(SceneDynamic, DistanceToTheObstaclesPresentAtT) {
  const auto s = parse_scene(kDynamic);
  ASSERT_TRUE(s) << s.error();
  const auto only = [&](std::size_t i) {
    return std::vector<DynamicObstacle>{s->dynamic_obstacles[i]};
  };
  // The person (r 150) is at (500, 0) at t = 5: 500 mm from (0, 0) minus its radius = 350 mm;
  // at (1000, 250) at t = 12.5: from (1000, -250) 500 - 150.
  EXPECT_NEAR(dynamic_obstacle_distance(only(0), {0, 0}, 5.0), 350.0, 1e-9);
  EXPECT_NEAR(dynamic_obstacle_distance(only(0), {1000, -250}, 12.5), 350.0, 1e-9);
  EXPECT_EQ(dynamic_obstacle_distance(only(0), {500, 100}, 5.0), 0.0);  // inside
  // The box [500, 700] x [-100, 100]: absent before 5 s, then 300 mm from (200, 0) and
  // hypot(100, 100) from the corner's outside (800, 200); 0 inside.
  EXPECT_EQ(dynamic_obstacle_distance(only(1), {200, 0}, 4.0),
            std::numeric_limits<double>::infinity());
  EXPECT_NEAR(dynamic_obstacle_distance(only(1), {200, 0}, 5.0), 300.0, 1e-9);
  EXPECT_NEAR(dynamic_obstacle_distance(only(1), {800, 200}, 6.0), std::sqrt(2.0) * 100, 1e-9);
  EXPECT_EQ(dynamic_obstacle_distance(only(1), {600, 0}, 6.0), 0.0);
  // All of them: the nearest present one wins. At t = 0.5 from (-300, 0): the standing
  // circle is not there yet; the person at (50, 0) is 350 - 150 = 200 away; the loop at (0,0)
  // 300 - 50 = 250; the small one at (50, 0): 350 - 10 = 340.
  EXPECT_NEAR(dynamic_obstacle_distance(s->dynamic_obstacles, {-300, 0}, 0.5), 200.0, 1e-9);
  // At t = 2 the standing circle at (-300, 400), r 80, is 400 - 80 = 320 from (-300, 0); the
  // person at (200, 0) 500 - 150 = 350; the loop at (0, 0) 250; the small one at (300, 0) 590.
  EXPECT_NEAR(dynamic_obstacle_distance(s->dynamic_obstacles, {-300, 0}, 2.0), 250.0, 1e-9);
}

TEST(SceneDynamic, RejectsBadDynamicObstaclesAndSonarsWithKeyPathAndReason) {
  struct Case {
    std::string text, expect;
  };
  const std::string g = kDynamic;
  const std::string person = "[[0, 0, 0], [1000, 0, 10], [1000, 500, 15]]";
  const std::string sonar0 =
      "{address: 0x21, x: 200, y: 0, phi: 0.1, fov: 0.4, range_min: 30, "
      "range_max: 2500, fail_at: 12.5}";
  std::string many_points = "[";
  for (int i = 0; i < 10001; ++i)
    many_points += (i ? ", [" : "[") + std::to_string(i) + ", 0, " + std::to_string(i) + "]";
  many_points += "]";
  std::string many_vertices = "[";
  for (std::size_t i = 0; i <= kMaxPolygonPoints; ++i)
    many_vertices += (i ? ", [" : "[") + std::to_string(1000 * std::cos(i * 1e-3)) + ", " +
                     std::to_string(1000 * std::sin(i * 1e-3)) + "]";
  many_vertices += "]";
  const Case cases[] = {
      {replace(g, person, "[[0, 0, 0], [1000, 0, 10], [1000, 500, 9]]"),
       "dynamic_obstacles[0].path[2][2]: time 9 s is before the previous point's 10 s"},
      {replace(g, person, "[[0, 0, 0], [1000, .inf, 10]]"),
       "dynamic_obstacles[0].path[1][1]: must be finite"},
      {replace(g, person, "[[0, 0]]"), "dynamic_obstacles[0].path[0]: must be a triple"},
      {replace(g, person, "[]"), "dynamic_obstacles[0].path: must be a non-empty list"},
      {replace(g, person, many_points),
       "dynamic_obstacles[0].path: has 10001 points, at most 10000"},
      {replace(g, "[[500, -100], [700, -100], [700, 100], [500, 100]]", many_vertices),
       fmt::format("dynamic_obstacles[1].points: has {} points, at most {}", kMaxPolygonPoints + 1,
                   kMaxPolygonPoints)},
      {replace(g, "[[0, 0, 2], [100, 0, 4], [0, 0, 6]], loop: true", "[[0, 0, 2]], loop: true"),
       "dynamic_obstacles[2].path: a loop needs at least 2 points"},
      {replace(g, "[[0, 0, 2], [100, 0, 4], [0, 0, 6]], loop: true",
               "[[0, 0, 2], [100, 0, 2]], loop: true"),
       "dynamic_obstacles[2].path: a loop needs at least 2 points and a last t greater"},
      {replace(g, "loop: true", "loop: sometimes"),
       "dynamic_obstacles[2].loop: must be true or false"},
      {replace(g, "x: -300, y: 400, appear: 1", "x: -300, y: 400, loop: true"),
       "dynamic_obstacles[3].loop: needs a path"},
      {replace(g, "x: -300, y: 400, appear: 1", "x: -300, appear: 1"),
       "dynamic_obstacles[3].y: missing"},
      {replace(g, "x: -300, y: 400, appear: 1", "x: -300, y: 400, path: [[0, 0, 0]]"),
       "dynamic_obstacles[3]: give either x, y (standing) or path (moving), not both"},
      {replace(g, "r: 150,", "r: -1,"), "dynamic_obstacles[0].r: must be >= 0 mm"},
      {replace(g, "r: 150,", ""), "dynamic_obstacles[0].r: missing"},
      {replace(g, "appear: 5.0, vanish: 20.0", "appear: 5.0, vanish: 5.0"),
       "dynamic_obstacles[1].vanish: must be > appear"},
      {replace(g, "appear: 5.0", "appear: 5.0, path: [[0, 0, 0]]"),
       "dynamic_obstacles[1].path: unknown key"},
      {replace(g, "name: person", "speed: 3"), "dynamic_obstacles[0].speed: unknown key"},
      {replace(g, "type: polygon", "type: person"),
       "dynamic_obstacles[1].type: must be 'circle' or 'polygon'"},
      {replace(g, "[[500, -100], [700, -100], [700, 100], [500, 100]]",
               "[[0, 0], [4, 2], [4, 0], [0, 3]]"),
       "dynamic_obstacles[1].points: edges 0 and 2 cross"},
      {std::string(kGood) + "dynamic_obstacles: 3\n", "dynamic_obstacles: must be a list"},
      {std::string(kGood) + "sonars: {address: 1}\n", "sonars: must be a list"},
      {replace(g, "address: 34", "address: 0x21"),
       "sonars[1].address: 0x21 is already used by sonars[0]"},
      {replace(g, "address: 34", "address: 0"), "sonars[1].address: must be in 0x01..0xFF"},
      {replace(g, "address: 34", "address: 256"), "sonars[1].address: must be in 0x01..0xFF"},
      {replace(g, "address: 34", "address: front"), "sonars[1].address: must be an integer"},
      {replace(g, "address: 34", "address: 17.5"), "sonars[1].address: must be an integer"},
      {replace(g, "{address: 34, ", "{"), "sonars[1].address: missing"},
      {replace(g, "fov: 0.4", "fov: 0"), "sonars[0].fov: must be in (0, pi)"},
      {replace(g, "fov: 0.4", "fov: 3.2"), "sonars[0].fov: must be in (0, pi)"},
      {replace(g, "range_min: 30", "range_min: 2500"), "sonars[0].range_max: must be > range_min"},
      {replace(g, "range_min: 30", "range_min: -1"), "sonars[0].range_min: must be >= 0"},
      {replace(g, "fail_at: 12.5", "fail_at: .nan"), "sonars[0].fail_at: must be finite"},
      {replace(g, "fail_at: 12.5", "range: 12.5"), "sonars[0].range: unknown key"},
      {replace(g, sonar0, "[1, 2]"), "sonars[0]: must be a mapping"},
  };
  for (const auto& c : cases) {
    const auto s = parse_scene(c.text, "s.yaml");
    ASSERT_FALSE(s) << "accepted a scene that should fail with: " << c.expect;
    EXPECT_NE(s.error().find(c.expect), std::string::npos)
        << s.error() << "\n  expected: " << c.expect;
  }
}

TEST(SceneDynamic, BoundingCircleHoldsTheWholeShape) {
  const PolygonObstacle l{{{0, 0}, {400, 0}, {400, 100}, {100, 100}, {100, 300}, {0, 300}}};
  const auto b = bounding_circle(l);
  // The bounding box is 400 x 300 around (200, 150): every vertex within half its diagonal.
  EXPECT_NEAR(b.centre.x, 200, 1e-12);
  EXPECT_NEAR(b.centre.y, 150, 1e-12);
  EXPECT_NEAR(b.r, 250, 1e-9);
  for (const Vec2& p : l.points) EXPECT_LE((p - b.centre).norm(), b.r + 1e-9);
  const auto c = bounding_circle(CircleObstacle{{5, 6}, 7});
  EXPECT_EQ(c.centre, (Vec2{5, 6}));
  EXPECT_EQ(c.r, 7);
}
