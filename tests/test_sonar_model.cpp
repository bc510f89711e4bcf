// The sonar geometry model against hand-computed cases and a brute-force
// oracle (dense samples of the shape, kept when their direction is in the cone).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/units.hpp"
#include "planning/geometry.hpp"
#include "sim/sonar_model.hpp"
#include "sweep.hpp"

using namespace mecanum;
using namespace mecanum::sim;

namespace {

constexpr double kHalf15 = 15 * kPi / 180;

PolygonObstacle box(double x0, double y0, double x1, double y1) {
  return {{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}};
}

Scene empty_hall() {
  Scene s;
  s.workspace = {-5000, 5000, -5000, 5000};
  s.vehicle_radius = 275;
  return s;  // the kit's four sonars by default
}

const SonarMount& mount(const Scene& s, std::uint8_t address) {
  for (const auto& m : s.sonars)
    if (m.address == address) return m;
  throw std::runtime_error("no such sonar");
}

/// Oracle: the nearest of many points sampled inside the shape whose direction from the apex
/// lies within the cone (angle test with atan2, independent of the half-plane clipping).
std::optional<double> sampled(Vec2 apex, double axis, double half, const Obstacle& o,
                              std::mt19937_64& rng) {
  Vec2 lo, hi;
  if (const auto* c = std::get_if<CircleObstacle>(&o)) {
    lo = c->centre - Vec2{c->r, c->r}, hi = c->centre + Vec2{c->r, c->r};
  } else {
    const auto& p = std::get<PolygonObstacle>(o).points;
    lo = hi = p.front();
    for (const Vec2& q : p)
      lo = {std::min(lo.x, q.x), std::min(lo.y, q.y)},
      hi = {std::max(hi.x, q.x), std::max(hi.y, q.y)};
  }
  auto inside = [&](Vec2 q) {
    if (const auto* c = std::get_if<CircleObstacle>(&o)) return (q - c->centre).norm() <= c->r;
    return geom::point_in_polygon(q, std::get<PolygonObstacle>(o).points);
  };
  std::uniform_real_distribution<double> ux(lo.x, hi.x), uy(lo.y, hi.y);
  double best = INFINITY;
  for (int k = 0; k < 200000; ++k) {
    const Vec2 q{ux(rng), uy(rng)};
    const double off = std::remainder((q - apex).angle() - axis, 2 * kPi);
    if (std::abs(off) <= half && inside(q)) best = std::min(best, (q - apex).norm());
  }
  if (!std::isfinite(best)) return std::nullopt;
  return best;
}

}  // namespace

TEST(SonarGeometry, HandComputedCases) {
  const Vec2 o{0, 0};
  // A box face-on at 500 mm.
  EXPECT_NEAR(*nearest_in_cone(o, 0.0, kHalf15, box(500, -300, 700, 300)), 500.0, 1e-9);
  // A circle straight ahead: centre 1000, radius 100.
  EXPECT_NEAR(*nearest_in_cone(o, 0.0, kHalf15, CircleObstacle{{1000, 0}, 100}), 900.0, 1e-9);
  // A circle whose centre (21.8 deg) is outside the 15 deg half cone but whose disc pokes in:
  // the nearest point in the cone is where the 15 deg ray enters it,
  // s = c.d - sqrt((c.d)^2 - |c|^2 + r^2) with d = (cos 15, sin 15), c = (1000, 400), r = 200.
  EXPECT_NEAR(*nearest_in_cone(o, 0.0, kHalf15, CircleObstacle{{1000, 400}, 200}), 915.4058, 1e-3);
  // The same circle farther out to the side (angular edge at 21 deg): not in the cone.
  EXPECT_FALSE(nearest_in_cone(o, 0.0, kHalf15, CircleObstacle{{1000, 600}, 200}));
  // A box the axis misses: x 500..700, y 200..600, seen by a 30 deg half cone. Its nearest
  // corner (500, 200) is at 21.8 deg, inside: sqrt(500^2 + 200^2). A single ray on the axis
  // would see nothing.
  EXPECT_NEAR(*nearest_in_cone(o, 0.0, 30 * kPi / 180, box(500, 200, 700, 600)),
              std::sqrt(290000.0), 1e-9);
  // With a 15 deg half cone the 15 deg ray passes below the box (y = 134 at x = 500) and
  // leaves x <= 700 before reaching y = 200 (at x = 746): nothing.
  EXPECT_FALSE(nearest_in_cone(o, 0.0, kHalf15, box(500, 200, 700, 600)));
  // A box edge crossing the cone at a slant: the segment (600, -400) .. (400, 400) enters the
  // 15 deg cone; the nearest point of the clipped edge is its foot from the origin if that lies
  // in the cone: the line is 4x + y = 2000, foot (4, 1) * 2000 / 17 = (470.6, 117.6), at 14.04
  // deg: distance 2000 / sqrt(17).
  const PolygonObstacle slant{{{600, -400}, {400, 400}, {900, 400}, {900, -400}}};
  EXPECT_NEAR(*nearest_in_cone(o, 0.0, kHalf15, slant), 2000 / std::sqrt(17.0), 1e-9);
  // Behind the sensor: nothing. Apex inside a shape: 0.
  EXPECT_FALSE(nearest_in_cone(o, 0.0, kHalf15, box(-700, -300, -500, 300)));
  EXPECT_FALSE(nearest_in_cone(o, 0.0, kHalf15, CircleObstacle{{-1000, 0}, 500}));
  EXPECT_EQ(*nearest_in_cone(o, 0.0, kHalf15, box(-10, -10, 10, 10)), 0.0);
  EXPECT_EQ(*nearest_in_cone(o, 0.0, kHalf15, CircleObstacle{{50, 0}, 60}), 0.0);
  // The axis turned: a box at 500 mm straight up, seen by a sensor looking up (pi/2).
  EXPECT_NEAR(*nearest_in_cone({100, 100}, kPi / 2, kHalf15, box(-200, 600, 400, 900)), 500.0,
              1e-9);
}

TEST(SonarGeometry, AgreesWithABruteForceOracleOnRandomShapes) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> pos(-1500, 1500), ang(-kPi, kPi), half(0.05, 1.4),
      size(30, 400);
  int seen = 0;
  for (int k = 0; k < mecanum::testing::sweep(40); ++k) {
    const Vec2 apex{pos(rng) * 0.2, pos(rng) * 0.2};
    const double axis = ang(rng), h = half(rng);
    Obstacle o;
    if (k % 2 == 0) {
      o = CircleObstacle{{pos(rng), pos(rng)}, size(rng)};
    } else {  // a random convex-or-not quadrilateral: a star around a centre
      const Vec2 c{pos(rng), pos(rng)};
      PolygonObstacle p;
      for (int i = 0; i < 5; ++i)
        p.points.push_back(c + rotate({size(rng), 0}, i * 2 * kPi / 5 + 0.3 * ang(rng) / kPi));
      o = p;
    }
    const auto got = nearest_in_cone(apex, axis, h, o);
    const auto want = sampled(apex, axis, h, o, rng);
    if (want) {
      ++seen;
      ASSERT_TRUE(got) << "case " << k << ": the oracle sees the shape at " << *want;
      // Samples lie inside the shape, so they are never nearer than the exact answer, and
      // 200000 of them over a <= 800 mm box leave gaps of a few mm.
      EXPECT_LE(*got, *want + 1e-9) << "case " << k;
      EXPECT_GT(*got, *want - 15.0) << "case " << k;
    } else if (got) {
      // The oracle can miss a sliver of the shape at the cone's edge; it must be a sliver.
      const auto wider = sampled(apex, axis, h + 0.02, o, rng);
      EXPECT_TRUE(wider) << "case " << k << ": exact " << *got << ", nothing near the cone";
    }
  }
  // The full sweep exercised real echoes (the sanitizer build's tenth of it may see none).
  if (!mecanum::testing::kSanitized) {
    EXPECT_GT(seen, 40 / 6);
  }
}

TEST(SonarModelTest, FrontSonarFacingABoxAt500mmReads500PlusNoise) {
  Scene s = empty_hall();
  // Vehicle at the origin facing +x; the front sensor sits at x = 200: box face at x = 700.
  s.obstacles = {box(700, -400, 900, 400)};
  SonarModel ideal(s, SonarNoise::ideal(), 1);
  EXPECT_NEAR(*ideal.ping(0x12, {0, 0, 0}, 0.0, {}), 500.0, 1e-9);
  // Left, right and back sensors look into the empty hall (the border is not a wall).
  EXPECT_FALSE(ideal.ping(0x11, {0, 0, 0}, 0.0, {}));
  EXPECT_FALSE(ideal.ping(0x13, {0, 0, 0}, 0.0, {}));
  EXPECT_FALSE(ideal.ping(0x14, {0, 0, 0}, 0.0, {}));
  EXPECT_FALSE(ideal.ping(0x42, {0, 0, 0}, 0.0, {}));  // no sensor with that address

  SonarModel noisy(s, SonarNoise{}, 7);
  const int n = 20000;
  int echoes = 0;
  double sum = 0, sum2 = 0;
  for (int k = 0; k < n; ++k) {
    const auto r = noisy.ping(0x12, {0, 0, 0}, 0.0, {});
    if (!r) continue;
    ++echoes;
    sum += *r, sum2 += *r * *r;
  }
  const double mean = sum / echoes, sigma = std::sqrt(sum2 / echoes - mean * mean);
  EXPECT_NEAR(mean, 500.0, 0.5);                                    // unbiased
  EXPECT_NEAR(sigma, 0.01 * 500 + 5.0, 0.5);                        // 1 % + 5 mm
  EXPECT_NEAR(1.0 - static_cast<double>(echoes) / n, 0.02, 0.005);  // 2 % missed
}

TEST(SonarModelTest, MountPoseFollowsTheVehicle) {
  Scene s = empty_hall();
  s.obstacles = {box(1680, 500, 1900, 1500)};
  SonarModel m(s, SonarNoise::ideal(), 1);
  // Vehicle at (1000, 1000) facing +y: its right sensor (0, -180, -pi/2) sits at (1180, 1000)
  // and looks along +x, 500 mm to the box face at x = 1680.
  EXPECT_NEAR(*m.ping(0x11, {1000, 1000, kPi / 2}, 0.0, {}), 500.0, 1e-9);
  EXPECT_FALSE(m.ping(0x12, {1000, 1000, kPi / 2}, 0.0, {}));
}

TEST(SonarModelTest, RangeLimits) {
  Scene s = empty_hall();
  s.obstacles = {box(3300, -400, 3500, 400)};  // 3100 mm from the front sensor
  SonarModel far(s, SonarNoise::ideal(), 1);
  EXPECT_FALSE(far.ping(0x12, {0, 0, 0}, 0.0, {}));  // beyond range_max 3000: no echo
  EXPECT_NEAR(*far.ping(0x12, {200, 0, 0}, 0.0, {}), 2900.0, 1e-9);
  s.obstacles = {box(220, -400, 400, 400)};  // 20 mm from the front sensor
  SonarModel near(s, SonarNoise::ideal(), 1);
  EXPECT_EQ(*near.ping(0x12, {0, 0, 0}, 0.0, {}), 40.0);  // nearer than range_min reads range_min
  s.sonars = {};
  SonarModel none(s, SonarNoise::ideal(), 1);
  EXPECT_FALSE(none.ping(0x12, {0, 0, 0}, 0.0, {}));
}

TEST(SonarModelTest, DynamicObstaclesEchoOnlyWhileThereAndWhereTheyAre) {
  Scene s = empty_hall();
  DynamicObstacle boxed;
  boxed.shape = box(700, -400, 900, 400);
  boxed.appear = 5.0;
  boxed.vanish = 20.0;
  DynamicObstacle person;  // walks from (2200, 0) at t = 0 to (1200, 0) at t = 10, r 200
  person.shape = CircleObstacle{{2200, 0}, 200};
  person.path = {{2200, 0, 0}, {1200, 0, 10}};
  s.dynamic_obstacles = {boxed, person};
  SonarModel m(s, SonarNoise::ideal(), 1);
  // Before the box appears the front sensor (x = 200) hears the person: 2200 - 200 - 200.
  EXPECT_NEAR(*m.ping(0x12, {0, 0, 0}, 0.0, {}), 1800.0, 1e-9);
  EXPECT_NEAR(*m.ping(0x12, {0, 0, 0}, 4.999, {}), 1800.0 - 499.9, 1e-6);
  EXPECT_NEAR(*m.ping(0x12, {0, 0, 0}, 5.0, {}), 500.0, 1e-9);  // the box, from 5 s on
  EXPECT_NEAR(*m.ping(0x12, {0, 0, 0}, 19.9, {}), 500.0, 1e-9);
  EXPECT_NEAR(*m.ping(0x12, {0, 0, 0}, 20.0, {}), 800.0, 1e-9);  // gone; the person at 1200
}

TEST(SonarModelTest, OtherVehiclesEchoAsDiscs) {
  const Scene s = empty_hall();
  SonarModel m(s, SonarNoise::ideal(), 1);
  const VehicleDisc other{{1200, 0}, 275, 1};
  // 1200 - 275 (the other's radius) - 200 (the sensor's mount) = 725.
  EXPECT_NEAR(*m.ping(0x12, {0, 0, 0}, 0.0, {&other, 1}), 725.0, 1e-9);
  EXPECT_FALSE(m.ping(0x14, {0, 0, 0}, 0.0, {&other, 1}));
  EXPECT_NEAR(*m.true_range(mount(s, 0x14), {2400, 0, 0}, 0.0, {&other, 1}), 725.0, 1e-9);
}

TEST(SonarModelTest, SameSeedSamePingsDifferentSeedOthers) {
  Scene s = empty_hall();
  s.obstacles = {box(700, -400, 900, 400)};
  auto run = [&](std::uint64_t seed) {
    SonarModel m(s, SonarNoise{}, seed);
    std::vector<double> out;
    for (int k = 0; k < 50; ++k) out.push_back(m.ping(0x12, {0, 0, 0}, 0.0, {}).value_or(-1));
    return out;
  };
  EXPECT_EQ(run(3), run(3));
  EXPECT_NE(run(3), run(4));
}
