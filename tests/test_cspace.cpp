#include <gtest/gtest.h>

#include <random>

#include "planning/cspace.hpp"
#include "planning/kdtree.hpp"
#include "planning_fixtures.hpp"

using namespace mecanum;
using namespace mecanum::testing;

namespace {
Scene one(Obstacle o, double radius = 100) {
  Scene s;
  s.workspace = {-1000, 1000, -1000, 1000};
  s.vehicle_radius = radius;
  s.safety_margin = 0;  // these tests are about the exact inflation by the radius
  s.obstacles = {std::move(o)};
  return s;
}
}  // namespace

TEST(CSpace, CircleInflationIsExactAndTouchingCollides) {
  const Scene s = one(CircleObstacle{{0, 0}, 150});
  const ConfigurationSpace cs(s);
  EXPECT_FALSE(cs.point_free({250, 0}));  // exactly on the inflated boundary
  EXPECT_TRUE(cs.point_free({250.000001, 0}));
  EXPECT_FALSE(cs.segment_free({-500, 250}, {500, 250}));  // tangent line touches
  EXPECT_TRUE(cs.segment_free({-500, 250.001}, {500, 250.001}));
  EXPECT_NEAR(cs.clearance({400, 0}), 150, 1e-12);
  EXPECT_FALSE(cs.point_free({1000.1, 0}));  // workspace
  EXPECT_TRUE(cs.point_free({1000, 999}));
  EXPECT_NE(cs.explain({100, 0}).find("inside obstacle 0 (circle, inflated) by 150.0 mm"),
            std::string::npos);
  EXPECT_NE(cs.explain({1200, 0}).find("outside the workspace by 200.0 mm"), std::string::npos);
  EXPECT_EQ(cs.explain({600, 0}), "");
}

TEST(CSpace, PolygonMinkowskiSumWithDisc) {
  // Square [0,100]^2 inflated by 50: rounded corners of radius 50.
  const Scene s = one(PolygonObstacle{{{0, 0}, {100, 0}, {100, 100}, {0, 100}}}, 50);
  const ConfigurationSpace cs(s);
  EXPECT_FALSE(cs.point_free({50, 50}));   // inside
  EXPECT_FALSE(cs.point_free({150, 50}));  // on the offset edge
  EXPECT_TRUE(cs.point_free({150.001, 50}));
  const double d = 50 / std::sqrt(2.0);
  EXPECT_FALSE(cs.point_free({100 + d, 100 + d}));  // on the corner arc
  EXPECT_TRUE(
      cs.point_free({100 + d + 0.01, 100 + d + 0.01}));  // just past it: rounded, not square
  EXPECT_TRUE(cs.point_free({149, 149}));  // inside the square offset, outside the arc
  EXPECT_FALSE(cs.segment_free({-200, 50}, {300, 50}));  // crosses the polygon
  EXPECT_TRUE(cs.segment_free({-200, 150.01}, {300, 150.01}));
  EXPECT_FALSE(cs.segment_free({40, 40}, {60, 60}));  // entirely inside
}

TEST(CSpace, AgreesWithTheIndependentOracleOnRandomSegments) {
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    const Scene s = random_scene(seed, SceneKind::kOpen);
    const ConfigurationSpace cs(s);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> x(-1500, 1500), y(-1000, 1000);
    for (int i = 0; i < 2000; ++i) {
      const Vec2 a{x(rng), y(rng)},
          b = i % 3 ? Vec2{x(rng), y(rng)} : a + Vec2{x(rng), y(rng)} * 0.05;
      const double oracle = segment_clearance_oracle(s, a, b);
      if (std::abs(oracle) < 1e-6) continue;  // on the boundary: either answer is fine
      // The margin keeps the centre that far from the workspace border too.
      const bool inside = inside_box(s.workspace, a, s.safety_margin) &&
                          inside_box(s.workspace, b, s.safety_margin);
      ASSERT_EQ(cs.segment_free(a, b), inside && oracle > 0) << "seed " << seed << " i " << i;
      if (!s.obstacles.empty()) {
        ASSERT_NEAR(cs.segment_clearance(a, b), oracle, 1e-6);
      }
    }
  }
}

TEST(KdTree, NearestAndRadiusMatchBruteForce) {
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(-5000, 5000);
  KdTree2 tree;
  std::vector<Vec2> pts;
  for (int i = 0; i < 20000; ++i) {
    pts.push_back({u(rng), u(rng)});
    EXPECT_EQ(tree.insert(pts.back()), static_cast<std::size_t>(i));
    if (i < 300) {  // small trees take the linear-scan path: same answers
      const Vec2 p{u(rng), u(rng)};
      double best = 1e300;
      for (const auto& x : pts) best = std::min(best, (x - p).norm_sq());
      ASSERT_EQ((pts[tree.nearest(p)] - p).norm_sq(), best);
    }
  }
  for (int q = 0; q < 500; ++q) {
    const Vec2 p{u(rng), u(rng)};
    std::size_t best = 0;
    for (std::size_t i = 1; i < pts.size(); ++i)
      if ((pts[i] - p).norm_sq() < (pts[best] - p).norm_sq()) best = i;
    ASSERT_EQ((pts[tree.nearest(p)] - p).norm_sq(), (pts[best] - p).norm_sq());
    std::vector<std::size_t> got;
    tree.within(p, 300, got);
    std::size_t expect = 0;
    for (const auto& x : pts) expect += (x - p).norm_sq() <= 300.0 * 300.0;
    ASSERT_EQ(got.size(), expect);
  }
}

TEST(CSpace, VehicleClearanceMatchesDenseSamplingWithBorderAndNoMargin) {
  // The clearance the plan reports is margin-independent and counts the
  // workspace border; checked against the oracle at points and by dense
  // sampling along segments (1 mm: the exact minimum is within 0.5 mm below).
  for (std::uint64_t seed = 0; seed < 30; ++seed) {
    Scene s = random_scene(seed, seed % 2 ? SceneKind::kNarrow : SceneKind::kOpen);
    s.safety_margin = 10.0 * static_cast<double>(seed % 7);
    const ConfigurationSpace cs(s);
    std::mt19937_64 rng(seed + 99);
    std::uniform_real_distribution<double> x(-1500, 1500), y(-1000, 1000);
    for (int i = 0; i < 200; ++i) {
      const Vec2 a{x(rng), y(rng)}, b = a + Vec2{x(rng), y(rng)} * 0.3;
      ASSERT_NEAR(cs.vehicle_clearance(a), vehicle_clearance_oracle(s, a), 1e-6) << seed;
      if (!inside_box(s.workspace, b)) continue;
      const double exact = cs.vehicle_clearance(a, b), sampled = sampled_segment_clearance(s, a, b);
      ASSERT_LE(exact, sampled + 1e-6) << "seed " << seed << " i " << i;
      ASSERT_GE(exact, sampled - 0.5 - 1e-6) << "seed " << seed << " i " << i;
    }
  }
}

TEST(CSpace, MarginKeepsTheCentreOffTheBorderAndIsExplained) {
  Scene s = one(CircleObstacle{{0, 0}, 100});
  s.safety_margin = 30;
  const ConfigurationSpace cs(s);
  EXPECT_FALSE(cs.point_free({985, 500}));  // 15 mm from the border, margin 30
  EXPECT_TRUE(cs.point_free({969, 500}));
  EXPECT_NE(cs.explain({985, 500}).find("15.0 mm from the workspace border"), std::string::npos)
      << cs.explain({985, 500});
  EXPECT_NEAR(cs.vehicle_clearance({985, 500}), 15, 1e-12);
  EXPECT_NEAR(cs.vehicle_clearance({300, 0}), 100, 1e-12);  // 300 - 100 - 100
  const ConfigurationSpace zero = cs.with_margin(0);
  EXPECT_TRUE(zero.point_free({985, 500}));
  EXPECT_EQ(zero.margin(), 0);
  EXPECT_EQ(zero.vehicle_radius(), 100);
  EXPECT_NEAR(zero.circles()[0].radius, 200, 1e-12);
  EXPECT_NEAR(zero.vehicle_clearance({300, 0}), cs.vehicle_clearance({300, 0}), 1e-12);
}
