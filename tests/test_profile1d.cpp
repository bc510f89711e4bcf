#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "trajectory/profile1d.hpp"

using namespace mecanum;

namespace {

// Independent closed forms of the optimal rest-to-rest duration (not the library's code path).
double trapezoid_optimum(double d, double v, double a) {
  d = std::abs(d);
  return d >= v * v / a ? d / v + v / a : 2.0 * std::sqrt(d / a);
}

double scurve_optimum(double d, double v, double a, double j) {
  d = std::abs(d);
  if (d == 0) return 0;
  // Acceleration from rest to speed w: time T(w), distance w T(w) / 2.
  auto t_acc = [&](double w) { return w >= a * a / j ? w / a + a / j : 2 * std::sqrt(w / j); };
  if (v * t_acc(v) <= d) return d / v + t_acc(v);  // reaches v: 2 T(v) + (d - v T(v)) / v
  // Peak w with w T(w) = d, found by bisection here.
  double lo = 0, hi = v;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (mid * t_acc(mid) <= d ? lo : hi) = mid;
  }
  return 2 * t_acc(lo);
}

struct Check {
  double max_v = 0, max_a = 0, max_j = 0, max_dv = 0;
};

Check scan(const MotionProfile& p, int n = 4000) {
  Check c;
  const double T = p.duration();
  AxisState prev = p.at(0);
  for (int i = 1; i <= n; ++i) {
    const AxisState s = p.at(T * i / n);
    c.max_v = std::max(c.max_v, std::abs(s.v));
    c.max_a = std::max(c.max_a, std::abs(s.a));
    c.max_dv = std::max(c.max_dv, std::abs(s.v - prev.v));
    prev = s;
  }
  for (const auto& seg : p.segments()) c.max_j = std::max(c.max_j, std::abs(seg.j));
  return c;
}

}  // namespace

TEST(Profile1D, TrapezoidAndTriangleDurationsAreOptimal) {
  const AxisLimits lim{200, 150, 0};
  EXPECT_NEAR(rest_to_rest_duration(1000, lim), 1000.0 / 200 + 200.0 / 150, 1e-12);
  EXPECT_NEAR(rest_to_rest_duration(100, lim), 2 * std::sqrt(100.0 / 150), 1e-12);  // triangle
  EXPECT_EQ(rest_to_rest_duration(0, lim), 0.0);
  const MotionProfile z = rest_to_rest(0, lim);
  EXPECT_EQ(z.duration(), 0.0);
  EXPECT_EQ(z.at(1.0).p, 0.0);
}

TEST(Profile1D, RandomRestToRestRespectLimitsAndEndExactly) {
  std::mt19937_64 rng(101);
  std::uniform_real_distribution<double> dist(-5000, 5000), lv(10, 800), la(10, 1000),
      lj(50, 20000), small(0, 5);
  for (int i = 0; i < 4000; ++i) {
    const bool jerk = i % 2 == 1;
    const AxisLimits lim{lv(rng), la(rng), jerk ? lj(rng) : 0.0};
    const double d = i % 7 == 0 ? small(rng) : dist(rng);
    const MotionProfile p = rest_to_rest(d, lim);
    const double expect =
        jerk ? scurve_optimum(d, lim.v, lim.a, lim.j) : trapezoid_optimum(d, lim.v, lim.a);
    ASSERT_NEAR(p.duration(), expect, 1e-9 * expect + 1e-12) << i;
    ASSERT_NEAR(rest_to_rest_duration(d, lim), expect, 1e-9 * expect + 1e-12);
    const Check c = scan(p);
    ASSERT_LE(c.max_v, lim.v * (1 + 1e-9));
    ASSERT_LE(c.max_a, lim.a * (1 + 1e-9));
    if (jerk) {
      ASSERT_LE(c.max_j, lim.j * (1 + 1e-12));
    }
    const AxisState end = p.at(p.duration());
    ASSERT_EQ(end.p, d);
    ASSERT_EQ(end.v, 0.0);
    // The integrated end of the last segment agrees with the target (no drift).
    if (!p.segments().empty()) {
      const AxisState just = p.at(p.duration() * (1 - 1e-12));
      ASSERT_NEAR(just.p, d, 1e-6 * std::max(1.0, std::abs(d)));
    }
    // Velocity continuous: no step larger than a * dt between samples.
    ASSERT_LE(c.max_dv, lim.a * p.duration() / 4000 * (1 + 1e-6) + 1e-12);
  }
}

TEST(Profile1D, StretchedToLongerDurationKeepsLimitsAndEndsOnTime) {
  std::mt19937_64 rng(202);
  std::uniform_real_distribution<double> dist(-3000, 3000), stretch(1.0, 4.0), lj(100, 5000);
  for (int i = 0; i < 4000; ++i) {
    const AxisLimits lim{200, 150, i % 2 ? lj(rng) : 0.0};
    const double d = dist(rng);
    const double T = rest_to_rest_duration(d, lim) * (i % 10 == 0 ? 1.0 : stretch(rng));
    auto p = rest_to_rest_in(d, T, lim);
    ASSERT_TRUE(p) << p.error();
    ASSERT_NEAR(p->duration(), T, 1e-9 * T);
    const Check c = scan(*p);
    ASSERT_LE(c.max_v, lim.v * (1 + 1e-9));
    ASSERT_LE(c.max_a, lim.a * (1 + 1e-9));
    const AxisState just = p->at(T * (1 - 1e-12));
    ASSERT_NEAR(just.p, d, 1e-6 * std::max(1.0, std::abs(d))) << i << " T=" << T;
    ASSERT_NEAR(just.v, 0.0, 1e-6);
  }
  EXPECT_FALSE(rest_to_rest_in(1000, 1.0, {200, 150, 0}));  // faster than possible
}

TEST(Profile1D, NonZeroBoundarySpeeds) {
  const AxisLimits lim{200, 150, 0};
  auto p = time_optimal_profile(500, 100, 50, lim);
  ASSERT_TRUE(p) << p.error();
  EXPECT_NEAR(p->at(0).v, 100, 1e-12);
  EXPECT_NEAR(p->at(p->duration() * (1 - 1e-12)).v, 50, 1e-6);
  EXPECT_NEAR(p->at(p->duration() * (1 - 1e-12)).p, 500, 1e-6);
  // 200 -> 0 needs 200^2 / (2 * 150) = 133.3 mm: 100 mm is not enough.
  auto bad = time_optimal_profile(100, 200, 0, lim);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find("unreachable"), std::string::npos);
  EXPECT_FALSE(time_optimal_profile(-1, 0, 0, lim));
  EXPECT_FALSE(time_optimal_profile(100, 300, 0, lim));
  // Exactly enough distance: pure deceleration.
  auto exact = time_optimal_profile(200.0 * 200.0 / 300.0, 200, 0, lim);
  ASSERT_TRUE(exact) << exact.error();
  EXPECT_NEAR(exact->duration(), 200.0 / 150.0, 1e-9);
}

TEST(Profile1D, RandomBoundarySpeedsWithJerk) {
  std::mt19937_64 rng(303);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 3000; ++i) {
    const AxisLimits lim{50 + 500 * u(rng), 50 + 500 * u(rng), i % 2 ? 100 + 5000 * u(rng) : 0};
    const double v0 = lim.v * u(rng), v1 = lim.v * u(rng);
    const double need = ramp_distance(v0, v1, lim);
    const double d = need + 2000 * u(rng) * u(rng);
    auto p = time_optimal_profile(d, v0, v1, lim);
    ASSERT_TRUE(p) << p.error();
    const Check c = scan(*p);
    ASSERT_LE(c.max_v, lim.v * (1 + 1e-9));
    ASSERT_LE(c.max_a, lim.a * (1 + 1e-9));
    const AxisState just = p->at(p->duration() * (1 - 1e-13));
    ASSERT_NEAR(just.p, d, 1e-6 * std::max(1.0, d));
    ASSERT_NEAR(just.v, v1, 1e-6 * lim.v);
    // Reaching speed: covering `need` from v0 really gets to v1 (for v1 > v0).
    if (v1 > v0) {
      ASSERT_NEAR(reachable_speed(v0, need, lim), v1, 1e-6 * lim.v);
    }
  }
}
