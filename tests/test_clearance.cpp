// The margin policy and the clearance of planned paths: default margin on
// untuned scenes, reduced and centred margin in narrow passages, exact path
// clearance against brute force, refusal below the tracking allowance, speed
// caps and blend tolerance.
#include <gtest/gtest.h>

#include "sweep.hpp"

#include <chrono>
#include <random>

#include "planning/clearance.hpp"
#include "planning/planner.hpp"
#include "planning_fixtures.hpp"

using namespace mecanum;
using namespace mecanum::testing;

namespace {

constexpr double kVehicle = 275;  // the thesis vehicle's radius

/// A wall across the hall (x in [-t/2, t/2]) with one gap whose free width is
/// `free_width` more than the vehicle's diameter, bottom edge at y = gap_y.
/// No safety_margin is set: the scene's default applies.
Scene gap_scene(double free_width, double gap_y, double t, Vec2 start, Vec2 goal) {
  Scene s;
  s.name = "gap";
  s.workspace = {-2000, 2000, -1500, 1500};
  s.vehicle_radius = kVehicle;
  const double top = gap_y + 2 * kVehicle + free_width;
  s.obstacles = {
      PolygonObstacle{{{-t / 2, -1500}, {t / 2, -1500}, {t / 2, gap_y}, {-t / 2, gap_y}}},
      PolygonObstacle{{{-t / 2, top}, {t / 2, top}, {t / 2, 1500}, {-t / 2, 1500}}}};
  s.start = {start.x, start.y, 0};
  s.goal = {goal.x, goal.y, 0};
  return s;
}

PlanResult plan_scene(const Scene& s, const std::string& planner = "visibility",
                      std::uint64_t seed = 1) {
  const ConfigurationSpace cs(s);
  PlannerOptions o;
  o.planner = planner;
  o.seed = seed;
  o.max_time = 5.0;  // generous: iteration bounds decide, runs are repeatable
  // Enough for these open halls; where the full margin does not fit, this is
  // what a sampling planner spends before the margin policy takes over.
  o.max_iterations = 5000;
  o.attempts = 3;
  return plan({&cs, s.start.position(), s.goal.position()}, o);
}

/// Every segment's reported clearance against dense sampling (1 mm), and
/// min_clearance against the least of them.
void expect_clearance_matches_brute_force(const Scene& s, const PlanResult& r,
                                          const std::string& what) {
  ASSERT_EQ(r.segment_clearance.size(), r.path.size() - 1) << what;
  double least = 1e300;
  for (std::size_t i = 0; i + 1 < r.path.size(); ++i) {
    const double sampled = sampled_segment_clearance(s, r.path[i], r.path[i + 1]);
    ASSERT_LE(r.segment_clearance[i], sampled + 1e-6) << what << " segment " << i;
    ASSERT_GE(r.segment_clearance[i], sampled - 0.5 - 1e-6) << what << " segment " << i;
    least = std::min(least, sampled);
  }
  EXPECT_LE(r.min_clearance, least + 1e-6) << what;
  EXPECT_GE(r.min_clearance, least - 0.5 - 1e-6) << what;
}

/// Points every `step` mm along the path.
std::vector<Vec2> samples(const std::vector<Vec2>& path, double step) {
  std::vector<Vec2> out;
  for (std::size_t i = 1; i < path.size(); ++i) {
    const Vec2 a = path[i - 1], b = path[i];
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
    for (int k = 0; k < n; ++k) out.push_back(a + (b - a) * (static_cast<double>(k) / n));
  }
  out.push_back(path.back());
  return out;
}

}  // namespace

TEST(Clearance, UntunedSceneGetsTheDefaultMarginWhereItFits) {
  // A wide gap (300 mm free): the full default margin fits, nothing reduced.
  const Scene s = gap_scene(300, -200, 200, {-1500, -900}, {1500, -700});
  ASSERT_EQ(s.safety_margin, kDefaultSafetyMargin);
  for (const char* p : {"visibility", "rrt-connect", "rrt-star"}) {
    const PlanResult r = plan_scene(s, p);
    ASSERT_TRUE(r.ok()) << p << ": " << r.message;
    EXPECT_FALSE(r.margin_reduced) << p;
    EXPECT_EQ(r.margin, kDefaultSafetyMargin);
    EXPECT_EQ(r.margin_used, kDefaultSafetyMargin);
    EXPECT_GE(r.min_clearance, kDefaultSafetyMargin) << p;
    EXPECT_TRUE(r.narrow.empty()) << p;
    expect_clearance_matches_brute_force(s, r, p);
  }
}

TEST(Clearance, A110MillimetreFreeGapIsCrossedInItsMiddle) {
  // 110 mm free: 55 mm a side, less than the 60 mm margin. The path must be
  // planned with the margin reduced to 55 and keep equal clearance to both
  // edges wherever it is inside the gap, whatever the approach angle.
  std::mt19937_64 rng(110);
  std::uniform_real_distribution<double> gy(-900, 300), th(50, 600), sy(-1300, 1300);
  for (int k = 0; k < mecanum::testing::sweep(12); ++k) {
    const double gap_y = gy(rng), t = th(rng);
    const Scene s = gap_scene(110, gap_y, t, {-1600, sy(rng)}, {1600, sy(rng)});
    const double top = gap_y + 2 * kVehicle + 110;
    for (const char* p : {"visibility", "rrt-connect"}) {
      const std::string what = std::string(p) + " case " + std::to_string(k);
      const PlanResult r = plan_scene(s, p, static_cast<std::uint64_t>(k));
      ASSERT_TRUE(r.ok()) << what << ": " << r.message;
      EXPECT_TRUE(r.margin_reduced) << what;
      EXPECT_NEAR(r.margin_used, 55, 0.05) << what;
      EXPECT_NEAR(r.min_clearance, 55, 0.5) << what;
      ASSERT_EQ(r.narrow.size(), 1u) << what;
      EXPECT_NEAR(r.narrow[0].where.y, gap_y + kVehicle + 55, 3) << what;
      EXPECT_FALSE(r.warnings.empty()) << what;
      expect_clearance_matches_brute_force(s, r, what);
      int inside = 0;
      for (const Vec2 q : samples(r.path, 2.0)) {
        if (std::abs(q.x) > t / 2) continue;
        const double below = q.y - gap_y - kVehicle, above = top - q.y - kVehicle;
        ASSERT_NEAR(below, above, 1.0) << what << " at x " << q.x;
        ++inside;
      }
      EXPECT_GT(inside, 10) << what;
    }
  }
}

TEST(Clearance, ShippedUntunedGapSceneIsCentredAndDrivable) {
  const auto s = load_scene(std::string(MECANUM_SOURCE_DIR) + "/scenes/untuned-gap.yaml");
  ASSERT_TRUE(s) << s.error();
  EXPECT_FALSE(s->safety_margin_set);
  const PlanResult r = plan_scene(*s);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_TRUE(r.margin_reduced);
  EXPECT_NEAR(r.min_clearance, 55, 0.5);
  for (const Vec2 q : samples(r.path, 2.0))
    if (std::abs(q.x) <= 100) {
      ASSERT_NEAR(q.y, 300, 3.0) << q.x;  // gap from -30 to 630
    }
  expect_clearance_matches_brute_force(*s, r, "untuned-gap");
}

TEST(Clearance, RandomScenesKeepTheMarginWhereItFitsAndCentreElsewhere) {
  // Walls of circles with a gap of random free width (20..200 mm beyond the
  // vehicle) plus random clutter, default margin. Oracle: (1) brute-force
  // clearance of every segment; (2) with the full margin, every segment keeps
  // it; (3) with a reduced one, wherever the path is below the margin, no
  // point on the normal through it (within the same free interval) has more
  // clearance than the path, up to the margin: the path is in the middle.
  int reduced = 0, full = 0, too_narrow = 0;
  for (std::uint64_t seed = 0; seed < static_cast<std::uint64_t>(mecanum::testing::sweep(80));
       ++seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    Scene s;
    s.workspace = {-1500, 1500, -1000, 1000};
    s.vehicle_radius = 150 + 150 * u(rng);
    const double r = 60, gap_y = -500 + 1000 * u(rng), free_width = 20 + 180 * u(rng);
    const double gap = 2 * (r + s.vehicle_radius) + free_width;  // centre distance
    const double pitch = 1.5 * (r + s.vehicle_radius);
    for (double y = -1000 - r; y < 1000 + pitch; y += pitch)
      if (std::abs(y - gap_y) >= gap / 2) s.obstacles.emplace_back(CircleObstacle{{0, y}, r});
    s.obstacles.emplace_back(CircleObstacle{{0, gap_y - gap / 2}, r});
    s.obstacles.emplace_back(CircleObstacle{{0, gap_y + gap / 2}, r});
    for (int i = 0, n = static_cast<int>(rng() % 4); i < n; ++i)
      s.obstacles.emplace_back(
          CircleObstacle{{-1400 + 2800 * u(rng), -900 + 1800 * u(rng)}, 40 + 150 * u(rng)});
    const ConfigurationSpace zero = ConfigurationSpace(s).with_margin(0);
    auto free_point = [&](double x0, double x1) {
      for (int i = 0; i < 10000; ++i) {
        const Vec2 p{x0 + (x1 - x0) * u(rng), -1000 + 2000 * u(rng)};
        if (zero.vehicle_clearance(p) > 70) return p;
      }
      return Vec2{NAN, NAN};
    };
    const Vec2 a = free_point(-1400, -400), b = free_point(400, 1400);
    if (!std::isfinite(a.x) || !std::isfinite(b.x)) continue;
    s.start = {a.x, a.y, 0};
    s.goal = {b.x, b.y, 0};
    const PlanResult res = plan_scene(s);
    if (res.status == PlanStatus::kNoPath) continue;  // clutter closed the gap
    const std::string what = "seed " + std::to_string(seed);
    if (res.status == PlanStatus::kTooNarrow) {  // clutter made it narrower than the allowance
      EXPECT_LT(res.min_clearance, kTrackingAllowance) << what;
      ++too_narrow;
    } else {
      ASSERT_TRUE(res.ok()) << what << ": " << res.message;
    }
    expect_clearance_matches_brute_force(s, res, what);
    if (!res.margin_reduced) {
      ++full;
      for (double c : res.segment_clearance) ASSERT_GE(c, kDefaultSafetyMargin) << what;
      continue;
    }
    ++reduced;
    if (seed % 4 == 0) {  // determinism: the same scene plans to the same path
      const PlanResult again = plan_scene(s);
      EXPECT_EQ(again.path, res.path) << what;
      EXPECT_EQ(again.margin_used, res.margin_used) << what;
    }
    EXPECT_GE(res.min_clearance, res.margin_used - 1e-6) << what;
    EXPECT_LT(res.margin_used, kDefaultSafetyMargin) << what;
    for (const Vec2 q : samples(res.path, 5.0)) {
      if ((q - a).norm() < 400 || (q - b).norm() < 400) continue;
      const double c = vehicle_clearance_oracle(s, q);
      if (c >= kDefaultSafetyMargin - 1) continue;
      // The path's local direction from the nearest vertex pair.
      std::size_t k = 1;
      double best = 1e300;
      for (std::size_t i = 1; i < res.path.size(); ++i) {
        const double d = seg_point_dist(res.path[i - 1], res.path[i], q);
        if (d < best) best = d, k = i;
      }
      const Vec2 dir = res.path[k] - res.path[k - 1];
      const Vec2 n = Vec2{-dir.y, dir.x} / dir.norm();
      double most = c;
      for (int side : {-1, 1})
        for (double t = 0.5; t < 2 * kDefaultSafetyMargin; t += 0.5) {
          const double ct = vehicle_clearance_oracle(s, q + n * (side * t));
          if (ct <= 0) break;  // left the free interval
          most = std::max(most, ct);
        }
      ASSERT_GE(c, std::min(kDefaultSafetyMargin, most) - 2.0)
          << what << " at (" << q.x << ", " << q.y << ")";
    }
  }
  RecordProperty("reduced", reduced);
  RecordProperty("full", full);
  RecordProperty("too_narrow", too_narrow);
  // A quarter of the scenes each way (20 of 80), few too narrow (8 of 80):
  // the sweep exercises both branches, not one.
  EXPECT_GE(reduced, mecanum::testing::sweep(80) / 4);
  EXPECT_GE(full, mecanum::testing::sweep(80) / 4);
  EXPECT_LE(too_narrow, mecanum::testing::sweep(80) / 10);
}

TEST(Clearance, SameSeedSamePathWithAReducedMargin) {
  const Scene s = gap_scene(110, -400, 300, {-1500, 900}, {1500, -1100});
  for (const char* p : {"visibility", "rrt-connect"}) {
    const PlanResult a = plan_scene(s, p, 5), b = plan_scene(s, p, 5);
    ASSERT_TRUE(a.ok()) << a.message;
    EXPECT_EQ(a.path, b.path) << p;
    EXPECT_EQ(a.segment_clearance, b.segment_clearance) << p;
    EXPECT_EQ(a.margin_used, b.margin_used) << p;
  }
}

TEST(Clearance, TooNarrowForTheTrackingErrorIsRefusedAndSaysWhere) {
  // 8 mm free: 4 mm a side, below the 5 mm allowance.
  const Scene s = gap_scene(8, -300, 200, {-1500, -900}, {1500, -700});
  PlanResult r = plan_scene(s);
  EXPECT_EQ(r.status, PlanStatus::kTooNarrow);
  EXPECT_FALSE(r.ok());
  ASSERT_GE(r.path.size(), 2u);  // the path is there, to be looked at
  EXPECT_NEAR(r.min_clearance, 4, 0.05);
  EXPECT_NE(r.message.find("less than the 5.0 mm"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find(", -21)"), std::string::npos) << r.message;  // y of the gap's middle
  // Whoever accepts the risk can lower the allowance.
  const ConfigurationSpace cs(s);
  PlannerOptions o;
  o.planner = "visibility";
  o.allowance = 3;
  EXPECT_TRUE(plan({&cs, s.start.position(), s.goal.position()}, o).ok());
}

TEST(Clearance, ExplicitZeroMarginWarnsAndGrazingIsRefused) {
  Scene s = gap_scene(300, -200, 200, {-1500, -900}, {1500, -700});
  s.safety_margin = 0;
  s.safety_margin_set = true;
  const PlanResult r = plan_scene(s);
  EXPECT_EQ(r.status, PlanStatus::kTooNarrow);  // tangent to the wall's corner: 0.001 mm
  EXPECT_LT(r.min_clearance, 0.01);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find("safety_margin is 0"), std::string::npos);
  // A straight line away from everything is fine with margin 0.
  s.start = {-1500, -1300, 0};
  s.goal = {-500, -1300, 0};
  const PlanResult line = plan_scene(s);
  EXPECT_TRUE(line.ok()) << line.message;
  EXPECT_NEAR(line.min_clearance, 400 - kVehicle, 1e-9);  // goal 400 mm from the wall's face
}

TEST(Clearance, StartInsideTheMarginReducesItOnlyNearTheStart) {
  // The vehicle stands 20 mm from a wall: no path keeps 60 mm from its very
  // first point, so the margin is reduced; away from the start the band
  // restores the full margin.
  Scene s = gap_scene(600, -500, 200, {-100 - kVehicle - 20, -900}, {1500, 800});
  const PlanResult r = plan_scene(s);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_TRUE(r.margin_reduced);
  EXPECT_LE(r.margin_used, 20.0);
  EXPECT_NEAR(r.min_clearance, 20, 0.5);
  for (const Vec2 q : samples(r.path, 5.0))
    if ((q - s.start.position()).norm() > 200) {
      ASSERT_GE(vehicle_clearance_oracle(s, q), kDefaultSafetyMargin - 1.0) << q.x << ", " << q.y;
    }
  expect_clearance_matches_brute_force(s, r, "start in margin");
}

TEST(Clearance, PhysicallyBlockedStartIsStillInvalid) {
  Scene s = gap_scene(300, -200, 200, {-100 - kVehicle + 10, -900}, {1500, 800});
  const PlanResult r = plan_scene(s);
  EXPECT_EQ(r.status, PlanStatus::kInvalidStart);
  EXPECT_NE(r.message.find("inside obstacle 0 (polygon, inflated) by 10.0 mm"), std::string::npos)
      << r.message;
}

TEST(Clearance, SpeedCapsFollowClearanceDownToTheFloor) {
  PlanResult r;
  r.segment_clearance = {200, 60, 59, 45, 30, 15, 12.5, 5, 0};
  const auto caps = segment_speed_caps(r, 200);
  ASSERT_EQ(caps.size(), r.segment_clearance.size());
  const double expect[] = {200, 200, 200 * 59 / 60.0, 150, 100, 50, 50, 50, 50};
  for (std::size_t i = 0; i < caps.size(); ++i) EXPECT_NEAR(caps[i], expect[i], 1e-9) << i;
  // Never above cruise, even when the floor is.
  for (double c : segment_speed_caps(r, 40)) EXPECT_LE(c, 40);
  // Monotone in clearance over a dense sweep, between floor and cruise.
  PlanResult sweep;
  for (double c = -10; c < 100; c += 0.25) sweep.segment_clearance.push_back(c);
  const auto s = segment_speed_caps(sweep, 180, 60, 30);
  for (std::size_t i = 1; i < s.size(); ++i) {
    EXPECT_GE(s[i], s[i - 1]);
    EXPECT_GE(s[i], 30);
    EXPECT_LE(s[i], 180);
  }
  EXPECT_TRUE(segment_speed_caps(r, 0).empty());
  EXPECT_TRUE(segment_speed_caps(r, NAN).empty());
  EXPECT_TRUE(segment_speed_caps(r, 200, 0).empty());
  EXPECT_TRUE(segment_speed_caps(r, 200, 60, -1).empty());
}

TEST(Clearance, SpeedCapsOfAPlannedNarrowPath) {
  const Scene s = gap_scene(110, -200, 200, {-1500, -900}, {1500, -700});
  const PlanResult r = plan_scene(s);
  ASSERT_TRUE(r.ok()) << r.message;
  const auto caps = segment_speed_caps(r, s.limits.v);
  ASSERT_EQ(caps.size(), r.path.size() - 1);
  for (std::size_t i = 0; i < caps.size(); ++i) {
    const double c = r.segment_clearance[i];
    if (c >= kDefaultSafetyMargin) {
      EXPECT_EQ(caps[i], s.limits.v);
    } else if (c < kDefaultSafetyMargin - 1) {
      EXPECT_LT(caps[i], s.limits.v);
    }
  }
}

TEST(Clearance, BlendToleranceKeepsTheAllowanceAtEveryCorner) {
  PlanResult r;
  r.segment_clearance = {80, 40, 70};
  EXPECT_NEAR(safe_blend_tolerance(r, 30), 30, 1e-12);  // corners: min 40, 40 -> 35
  EXPECT_NEAR(safe_blend_tolerance(r, 50), 35, 1e-12);
  EXPECT_NEAR(safe_blend_tolerance(r, 0), 35, 1e-12);  // 0 = unlimited asked: the limit
  r.segment_clearance = {80, 3, 70};
  EXPECT_EQ(safe_blend_tolerance(r, 30), 0.5);  // never 0 (= unlimited downstream)
  r.segment_clearance = {3};
  EXPECT_EQ(safe_blend_tolerance(r, 30), 30);  // no corner
}

TEST(Clearance, AHugeHallStaysWithinTheTimeBudget) {
  // A kilometre-long hall with the 110 mm free gap in the middle: the band is
  // capped in vertices and the clock can cut it short; whatever comes back is
  // safe (never below the reduced margin) and the whole call is bounded.
  Scene s = gap_scene(110, -200, 200, {-1500, -900}, {1500, -700});
  s.workspace = {-500000, 500000, -1500, 1500};
  s.start = {-490000, -900, 0};
  s.goal = {490000, 1000, 0};
  const ConfigurationSpace cs(s);
  PlannerOptions o;
  o.planner = "visibility";
  o.max_time = 0.3;
  const auto t0 = std::chrono::steady_clock::now();
  const PlanResult r = plan({&cs, s.start.position(), s.goal.position()}, o);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(took, 2 * o.max_time + 0.5);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_TRUE(r.margin_reduced);
  EXPECT_GE(r.min_clearance, r.margin_used - 1e-6);
  for (std::size_t i = 0; i + 1 < r.path.size(); ++i)
    ASSERT_GT(cs.with_margin(0).vehicle_clearance(r.path[i], r.path[i + 1]), 0.0) << i;
}

TEST(Clearance, ASamplingPlannerOutOfBudgetIsNotMistakenForANarrowPassage) {
  // rrt with 20 iterations cannot cross the wide gap; the margin still fits,
  // so the exact planner's full-margin path comes back, with a warning.
  const Scene s = gap_scene(300, -200, 200, {-1500, -900}, {1500, -700});
  const ConfigurationSpace cs(s);
  PlannerOptions o;
  o.planner = "rrt";
  o.max_iterations = 20;
  const PlanResult r = plan({&cs, s.start.position(), s.goal.position()}, o);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.planner, "visibility");
  EXPECT_FALSE(r.margin_reduced);
  EXPECT_GE(r.min_clearance, kDefaultSafetyMargin);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find("found a path with the full margin"), std::string::npos);
  o.reduce_margin = false;  // without the policy: the planner's own answer
  EXPECT_EQ(plan({&cs, s.start.position(), s.goal.position()}, o).status, PlanStatus::kNoPath);
}
