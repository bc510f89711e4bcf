#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/angle.hpp"
#include "trajectory/trajectory.hpp"

using namespace mecanum;

namespace {

double scurve_optimum(double d, double v, double a, double j) {
  d = std::abs(d);
  if (d == 0) return 0;
  auto t_acc = [&](double w) { return w >= a * a / j ? w / a + a / j : 2 * std::sqrt(w / j); };
  if (v * t_acc(v) <= d) return d / v + t_acc(v);
  double lo = 0, hi = v;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (mid * t_acc(mid) <= d ? lo : hi) = mid;
  }
  return 2 * t_acc(lo);
}

/// Dense scan: limits, and continuity of velocity AND acceleration (the
/// acceleration may change by at most jerk * dt between samples).
void expect_jerk_limited(const Trajectory& tr, const Limits& lim, int n, const char* what) {
  const double T = tr.duration(), dt = T / n;
  const AxisLimits rot = lim.rotation();
  TrajectoryState prev = tr.at(0);
  for (int k = 1; k <= n; ++k) {
    const TrajectoryState s = tr.at(k * dt);
    ASSERT_LE(s.velocity.linear().norm(), lim.v * (1 + 1e-9)) << what;
    ASSERT_LE(s.acceleration.linear().norm(), lim.a * (1 + 1e-9)) << what;
    ASSERT_LE(std::abs(s.velocity.omega), lim.omega * (1 + 1e-9)) << what;
    ASSERT_LE(std::abs(s.acceleration.omega), lim.alpha * (1 + 1e-9)) << what;
    const double da = (s.acceleration.linear() - prev.acceleration.linear()).norm();
    ASSERT_LE(da, lim.jerk * dt * (1 + 1e-6) + 1e-9) << what << " t=" << k * dt;
    const double dalpha = std::abs(s.acceleration.omega - prev.acceleration.omega);
    ASSERT_LE(dalpha, rot.j * dt * (1 + 1e-6) + 1e-12) << what << " t=" << k * dt;
    prev = s;
  }
}

}  // namespace

TEST(JerkLimited, PointToPointIsOptimalAndSynchronous) {
  std::mt19937_64 rng(555);
  std::uniform_real_distribution<double> pos(-3000, 3000), ang(-7, 7), u(0, 1);
  for (int i = 0; i < 2000; ++i) {
    Limits lim;
    lim.jerk = Limits::kDefaultJerk;
    if (i % 2)
      lim = {50 + 400 * u(rng), 50 + 400 * u(rng), 0.5 + 4 * u(rng), 0.5 + 4 * u(rng),
             100 + 3000 * u(rng)};
    const Pose2 from{pos(rng), pos(rng), ang(rng)};
    Pose2 to{pos(rng), pos(rng), ang(rng)};
    if (i % 9 == 0) to = {from.x + 2 * u(rng), from.y - u(rng), to.phi};
    auto tr = plan_trajectory({from, {}, to, lim});
    ASSERT_TRUE(tr) << tr.error();
    const double len = (to.position() - from.position()).norm();
    const AxisLimits rot = lim.rotation();
    const double t_opt =
        std::max(scurve_optimum(len, lim.v, lim.a, lim.jerk),
                 scurve_optimum(angle_diff(to.phi, from.phi), rot.v, rot.a, rot.j));
    ASSERT_NEAR(tr->duration(), t_opt, 1e-9 * t_opt) << i;
    ASSERT_NEAR(tr->path_profile().duration(), tr->duration(), 1e-9 * tr->duration());
    ASSERT_NEAR(tr->heading_profile().duration(), tr->duration(), 1e-9 * tr->duration());
    for (const auto& seg : tr->path_profile().segments())
      ASSERT_LE(std::abs(seg.j), lim.jerk * (1 + 1e-9));
    expect_jerk_limited(*tr, lim, 2000, "ptp");
    // Straight: every sample on the line.
    const Vec2 d = to.position() - from.position();
    for (int k = 0; k <= 200 && len > 0; ++k) {
      const Vec2 p = tr->at(tr->duration() * k / 200).pose.position() - from.position();
      ASSERT_LE(std::abs(d.cross(p)) / len, 1e-6);
    }
    const auto end = tr->at(tr->duration());
    ASSERT_EQ(end.pose.x, to.x);
    ASSERT_EQ(end.pose.y, to.y);
    ASSERT_EQ(end.velocity, Twist2{});
    ASSERT_EQ(end.acceleration, Twist2{});
  }
}

TEST(JerkLimited, MultipointWithClothoidBlends) {
  std::mt19937_64 rng(666);
  std::uniform_real_distribution<double> pos(-2000, 2000), ang(-4, 4), u(0, 1);
  for (int i = 0; i < 400; ++i) {
    TrajectoryRequest r;
    r.from = {pos(rng), pos(rng), ang(rng)};
    r.to = {pos(rng), pos(rng), ang(rng)};
    for (int k = 0; k < 1 + i % 6; ++k) r.via.push_back({pos(rng), pos(rng)});
    r.limits.jerk = 200 + 2000 * u(rng);
    r.blend_radius = i % 7 == 0 ? 0.0 : 30 + 300 * u(rng);
    auto tr = plan_trajectory(r);
    ASSERT_TRUE(tr) << tr.error();
    expect_jerk_limited(*tr, r.limits, 6000, "multipoint");
    const auto end = tr->at(tr->duration());
    ASSERT_EQ(end.pose.x, r.to.x);
    ASSERT_EQ(end.pose.y, r.to.y);
    ASSERT_EQ(end.velocity, Twist2{});
    ASSERT_NEAR(tr->heading_profile().duration(), tr->duration(), 1e-9 * tr->duration());
  }
}

TEST(JerkLimited, ClothoidPathIsContinuousInPositionTangentAndCurvature) {
  const Vec2 pts[] = {{0, 0}, {1000, 0}, {1000, 800}, {-200, 100}};
  auto path = Path::through(pts, 200, BlendShape::kClothoid);
  ASSERT_TRUE(path);
  const auto& el = path->elements();
  ASSERT_EQ(el.size(), 3u + 2 * 2);  // 3 lines, 2 clothoid pairs
  for (std::size_t i = 1; i < el.size(); ++i) {
    const auto& a = el[i - 1];
    const auto& b = el[i];
    EXPECT_LE((a.point_at(a.length) - b.point_at(0)).norm(), 1e-9) << i;
    EXPECT_LE((a.tangent_at(a.length) - b.tangent_at(0)).norm(), 1e-12) << i;
    EXPECT_NEAR(a.curvature_at(a.length), b.curvature_at(0), 1e-12) << i;
  }
  // The first blend leaves and rejoins the lines where a 200 mm arc would:
  EXPECT_NEAR(el[0].length, 1000 - 200 * std::tan(kPi / 4), 1e-9);
}

TEST(JerkLimited, ClothoidSeriesMatchesNumericFresnel) {
  const double c = 1e-4;                            // 1/mm^2
  for (double tau : {10.0, 100.0, 150.0, 177.0}) {  // heading up to ~pi/2
    double x = 0, y = 0;
    const int n = 200000;
    for (int i = 0; i < n; ++i) {
      const double s = (i + 0.5) * tau / n, th = 0.5 * c * s * s;
      x += std::cos(th) * tau / n;
      y += std::sin(th) * tau / n;
    }
    const Vec2 q = clothoid_point(c, tau);
    EXPECT_NEAR(q.x, x, 1e-6 * tau);
    EXPECT_NEAR(q.y, y, 1e-6 * tau);
  }
}
