#include <gtest/gtest.h>

#include <queue>

#include "planning/planner.hpp"
#include "planning_fixtures.hpp"

using namespace mecanum;
using namespace mecanum::testing;

namespace {

void expect_valid_path(const Scene& s, const PlanResult& r, const std::string& what) {
  ASSERT_TRUE(r.ok()) << what << ": " << r.message;
  ASSERT_GE(r.path.size(), 2u) << what;
  EXPECT_EQ(r.path.front(), s.start.position()) << what;
  EXPECT_EQ(r.path.back(), s.goal.position()) << what;
  for (std::size_t i = 0; i < r.path.size(); ++i) {
    ASSERT_TRUE(inside_box(s.workspace, r.path[i], s.safety_margin)) << what << " vertex " << i;
    if (i == 0) continue;
    const double c = segment_clearance_oracle(s, r.path[i - 1], r.path[i]);
    ASSERT_GT(c, 0.0) << what << " segment " << i << " cuts an inflated obstacle by " << -c
                      << " mm";
  }
  EXPECT_NEAR(r.length, path_length(r.path), 1e-6);
}

PlannerOptions budget(const std::string& planner, std::uint64_t seed) {
  PlannerOptions o;
  o.planner = planner;
  o.seed = seed;
  o.max_iterations = planner == "rrt-star" ? 2500 : 20000;
  o.max_time = 5.0;  // generous: the iteration bound decides, so runs are repeatable
  o.attempts = 3;
  // These tests are about the planners in the space they are given: no
  // margin policy and no refusal (tests/test_clearance.cpp covers those).
  o.reduce_margin = false;
  o.allowance = 0;
  return o;
}

}  // namespace

TEST(Planners, PathsAreValidOnRandomOpenScenes) {
  for (std::uint64_t seed = 0; seed < 120; ++seed) {
    const Scene s = random_scene(seed, SceneKind::kOpen);
    if (!std::isfinite(s.start.x) || !std::isfinite(s.goal.x)) continue;
    const ConfigurationSpace cs(s);
    const PlanResult exact =
        plan({&cs, s.start.position(), s.goal.position()}, budget("visibility", seed));
    if (!exact.ok()) {  // obstacles may have closed the hall: then nobody may find a path
      for (const char* p : {"rrt", "rrt-connect"}) {
        const auto r = plan({&cs, s.start.position(), s.goal.position()}, budget(p, seed));
        EXPECT_EQ(r.status, PlanStatus::kNoPath) << p << " seed " << seed;
      }
      continue;
    }
    expect_valid_path(s, exact, "visibility seed " + std::to_string(seed));
    for (const char* p : {"rrt", "rrt-connect", "rrt-star"}) {
      const auto r = plan({&cs, s.start.position(), s.goal.position()}, budget(p, seed));
      expect_valid_path(s, r, std::string(p) + " seed " + std::to_string(seed));
      EXPECT_GE(r.length, exact.optimal_length * (1 - 1e-9)) << p << " beat the optimum: invalid";
      EXPECT_LE(r.length, r.raw_length + 1e-9) << p << ": smoothing made it longer";
    }
  }
}

TEST(Planners, NarrowPassagesAreFound) {
  // Gaps 5..55 mm wider than the vehicle. rrt-connect must find every one;
  // the thesis' rrt (fixed 150 mm steps, no goal bias) may run out of budget,
  // but whatever it returns must be valid.
  int scenes = 0, rrt_found = 0;
  for (std::uint64_t seed = 1000; seed < 1040; ++seed) {
    const Scene s = random_scene(seed, SceneKind::kNarrow);
    if (!std::isfinite(s.start.x) || !std::isfinite(s.goal.x)) continue;
    const ConfigurationSpace cs(s);
    const auto exact =
        plan({&cs, s.start.position(), s.goal.position()}, budget("visibility", seed));
    if (!exact.ok()) continue;  // random clutter closed the gap
    expect_valid_path(s, exact, "visibility narrow " + std::to_string(seed));
    auto o = budget("rrt-connect", seed);
    o.max_iterations = 200000;
    expect_valid_path(s, plan({&cs, s.start.position(), s.goal.position()}, o),
                      "rrt-connect narrow " + std::to_string(seed));
    o.planner = "rrt";
    const auto r = plan({&cs, s.start.position(), s.goal.position()}, o);
    if (r.ok()) {
      expect_valid_path(s, r, "rrt narrow " + std::to_string(seed));
      ++rrt_found;
    } else {
      EXPECT_EQ(r.status, PlanStatus::kNoPath);
    }
    ++scenes;
  }
  EXPECT_GT(scenes, 20);
  EXPECT_GE(rrt_found, scenes / 2);
}

TEST(Planners, UnreachableGoalEndsInNoPathWithinTheBudget) {
  for (std::uint64_t seed = 2000; seed < 2030; ++seed) {
    const Scene s = random_scene(seed, SceneKind::kBlocked);
    if (!std::isfinite(s.start.x) || !std::isfinite(s.goal.x)) continue;
    const ConfigurationSpace cs(s);
    for (const char* p : {"visibility", "rrt", "rrt-connect", "rrt-star"}) {
      auto o = budget(p, seed);
      o.max_iterations = 3000;
      const auto r = plan({&cs, s.start.position(), s.goal.position()}, o);
      ASSERT_EQ(r.status, PlanStatus::kNoPath) << p << " seed " << seed;
      EXPECT_FALSE(r.message.empty());
      EXPECT_TRUE(r.path.empty());
      if (std::string(p) != "visibility") {
        EXPECT_LE(r.iterations, o.max_iterations);
      }
    }
  }
}

TEST(Planners, TimeBudgetStopsAHopelessSearch) {
  const Scene s = random_scene(2001, SceneKind::kBlocked);
  const ConfigurationSpace cs(s);
  auto o = budget("rrt-connect", 1);
  o.max_iterations = 1u << 30;  // only the clock can stop it
  o.max_time = 0.05;
  const auto r = plan({&cs, s.start.position(), s.goal.position()}, o);
  EXPECT_EQ(r.status, PlanStatus::kNoPath);
}

TEST(Planners, SameSeedSamePath) {
  const Scene s = random_scene(7, SceneKind::kNarrow);
  const ConfigurationSpace cs(s);
  for (const char* p : {"rrt", "rrt-connect", "rrt-star", "visibility"}) {
    const auto a = plan({&cs, s.start.position(), s.goal.position()}, budget(p, 42));
    const auto b = plan({&cs, s.start.position(), s.goal.position()}, budget(p, 42));
    ASSERT_TRUE(a.ok()) << p << a.message;
    EXPECT_EQ(a.path, b.path) << p;
    if (std::string(p) != "visibility") {
      const auto c = plan({&cs, s.start.position(), s.goal.position()}, budget(p, 43));
      EXPECT_NE(a.raw_length, c.raw_length) << p << ": the seed must matter";
    }
  }
}

TEST(Planners, InvalidStartAndGoalAreNamedWithDepth) {
  // The default margin applies; a goal inside it but outside the obstacle
  // would be planned with a reduced margin, so the depth named is the
  // physical one (without the margin).
  Scene s;
  s.workspace = {-1000, 1000, -1000, 1000};
  s.vehicle_radius = 100;
  s.obstacles = {CircleObstacle{{0, 0}, 200}};
  const ConfigurationSpace cs(s);
  auto r = plan({&cs, {-1100, 0}, {800, 0}}, {});
  EXPECT_EQ(r.status, PlanStatus::kInvalidStart);
  EXPECT_NE(r.message.find("start is outside the workspace by 100.0 mm"), std::string::npos)
      << r.message;
  r = plan({&cs, {-800, 0}, {250, 0}}, {});
  EXPECT_EQ(r.status, PlanStatus::kInvalidGoal);
  EXPECT_NE(r.message.find("goal is inside obstacle 0 (circle, inflated) by 50.0 mm"),
            std::string::npos)
      << r.message;
  PlannerOptions bad;
  bad.planner = "a-star";
  EXPECT_EQ(plan({&cs, {-800, 0}, {800, 0}}, bad).status, PlanStatus::kInvalidInput);
}

// Brute-force reference: a dense visibility graph over points just outside
// every inflated obstacle boundary. Its shortest path is feasible and
// converges to the optimum from above as the sampling gets denser.
double brute_force_shortest(const Scene& s, int per_circle) {
  const ConfigurationSpace cs(s);
  std::vector<Vec2> pts{s.start.position(), s.goal.position()};
  const double grow = 0.05;  // mm outside the boundary
  for (const auto& c : cs.circles())
    for (int k = 0; k < per_circle; ++k) {
      const double a = kTwoPi * k / per_circle;
      const double r = (c.radius + grow) / std::cos(kPi / per_circle);
      pts.push_back(c.centre + Vec2{std::cos(a), std::sin(a)} * r);
    }
  for (const auto& p : cs.polygons())
    for (const Vec2& v : p.points)
      for (int k = 0; k < per_circle; ++k) {
        const double a = kTwoPi * k / per_circle;
        pts.push_back(v + Vec2{std::cos(a), std::sin(a)} *
                              ((cs.inflation() + grow) / std::cos(kPi / per_circle)));
      }
  std::vector<Vec2> nodes;
  for (const Vec2& p : pts)
    if (cs.point_free(p)) nodes.push_back(p);
  const std::size_t n = nodes.size();
  std::vector<double> dist(n, 1e300);
  std::vector<bool> done(n, false);
  dist[0] = 0;
  for (std::size_t it = 0; it < n; ++it) {  // O(n^2) Dijkstra, edges tested lazily
    std::size_t u = n;
    for (std::size_t i = 0; i < n; ++i)
      if (!done[i] && (u == n || dist[i] < dist[u])) u = i;
    if (u == n || dist[u] >= 1e300) break;
    done[u] = true;
    if (u == 1) break;
    for (std::size_t v = 0; v < n; ++v) {
      if (done[v]) continue;
      const double nd = dist[u] + (nodes[v] - nodes[u]).norm();
      if (nd < dist[v] && cs.segment_free(nodes[u], nodes[v])) dist[v] = nd;
    }
  }
  return dist[1];
}

TEST(Visibility, MatchesBruteForceOnSmallScenes) {
  int compared = 0;
  for (std::uint64_t seed = 3000; seed < 3030 && compared < 12; ++seed) {
    Scene s = random_scene(seed, SceneKind::kOpen);
    if (!std::isfinite(s.start.x) || !std::isfinite(s.goal.x)) continue;
    if (s.obstacles.size() > 4) s.obstacles.resize(4);
    const ConfigurationSpace cs(s);
    if (!cs.point_free(s.start.position()) || !cs.point_free(s.goal.position())) continue;
    const auto r = plan({&cs, s.start.position(), s.goal.position()}, budget("visibility", 1));
    const double brute = brute_force_shortest(s, 180);
    if (!r.ok()) {
      EXPECT_GE(brute, 1e300) << "brute force found a path visibility missed, seed " << seed;
      continue;
    }
    expect_valid_path(s, r, "visibility " + std::to_string(seed));
    EXPECT_LE(r.optimal_length, brute + 1e-6) << seed;  // exact <= any feasible path
    EXPECT_LE(brute, r.optimal_length * 1.002 + 0.5)
        << seed;  // and the dense graph converges to it
    EXPECT_LE(r.length, r.optimal_length * 1.001 + 0.1) << seed;  // polyline error bound
    ++compared;
  }
  EXPECT_GE(compared, 10);
}

TEST(Visibility, BenchmarkScenesReachTheBruteForceOptimum) {
  // The OMPL anchor scenes (bench/scenes), checked against the brute-force reference above, not
  // against the lengths this planner once printed (bench-scenes/README.md quotes those).
  for (const char* name : {"ompl-lab", "ompl-clutter", "ompl-narrow"}) {
    auto s = load_scene(std::string(MECANUM_SOURCE_DIR) + "/bench/scenes/" + name + ".yaml");
    ASSERT_TRUE(s) << s.error();
    // The benchmark scenes have no safety_margin key; the OMPL anchor was
    // measured without a margin.
    Scene sc = *s;
    sc.safety_margin = 0;
    const ConfigurationSpace cs(sc);
    const auto r = plan({&cs, s->start.position(), s->goal.position()}, budget("visibility", 1));
    ASSERT_TRUE(r.ok()) << r.message;
    const double brute = brute_force_shortest(sc, 180);
    EXPECT_LE(r.optimal_length, brute + 1e-6) << name;  // exact <= any feasible path
    EXPECT_LE(brute, r.optimal_length * 1.002 + 0.5) << name;
    expect_valid_path(sc, r, name);
  }
}

// A plan from a moving state round an obstacle square on the way: of two equally long
// detours the one on the side the vehicle already moves to; the other costs braking the
// part of the motion against it and regaining it (2 |v| (-v.d) / a mm for the first
// direction d: 533 mm at 200 mm/s and 150 mm/s^2 straight against it). A much shorter way still
// wins, and the length reported is the path's, not the charge.
TEST(Visibility, AFirstSegmentAgainstTheStartsMotionIsChargedWhatReversingItCosts) {
  Scene s;
  s.workspace = {-2500, 2500, -1500, 1500};
  s.vehicle_radius = 275;
  s.safety_margin = 0;
  s.obstacles.emplace_back(PolygonObstacle{{{500, -200}, {900, -200}, {900, 200}, {500, 200}}});
  s.start = {-300, 0, 0};
  s.goal = {2200, 0, 0};
  const ConfigurationSpace cs(s);
  const Vec2 start = s.start.position(), goal = s.goal.position();
  PlannerOptions o = budget("visibility", 1);
  auto side = [](const PlanResult& r) { return r.path.at(1).y > 0 ? 1 : -1; };
  for (const double vy : {200.0, -200.0}) {
    PlanningProblem pb{&cs, start, goal};
    pb.start_velocity = {0, vy};  // sideways: d.v = 102 mm/s either way, 272 mm
    pb.start_acceleration = 150;
    const PlanResult r = plan(pb, o);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_EQ(side(r), vy > 0 ? 1 : -1) << vy;
    expect_valid_path(s, r, "moving");
    // The optimum of the side taken: the geometry's (the obstacle is symmetric).
    const PlanResult plain = plan({&cs, start, goal}, o);
    EXPECT_NEAR(r.optimal_length, plain.optimal_length, 1e-6) << vy;
    EXPECT_LE(r.length, r.optimal_length * 1.001 + 0.1);
    // Off: the length alone, the same path whichever way it moves.
    PlannerOptions off = o;
    off.charge_start_motion = false;
    EXPECT_EQ(plan(pb, off).path, plain.path) << vy;
  }
  // The obstacle reaching far to the left: going right is 1.7 m shorter, far more than
  // reversing a leftward motion costs.
  Scene far = s;
  far.obstacles = {PolygonObstacle{{{500, -200}, {900, -200}, {900, 1200}, {500, 1200}}}};
  const ConfigurationSpace fcs(far);
  PlanningProblem pb{&fcs, start, goal};
  pb.start_velocity = {0, 200};
  pb.start_acceleration = 150;
  const PlanResult r = plan(pb, o);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(side(r), -1);
}
