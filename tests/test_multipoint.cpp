#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/angle.hpp"
#include "trajectory/trajectory.hpp"

using namespace mecanum;

namespace {

/// Reference minimum time along `path` by dense numerical integration: speed
/// <= v everywhere, total acceleration <= a (tangential and centripetal share
/// one friction circle on the arcs, so the reference may even speed up inside
/// an arc where our profile keeps constant speed). Stops where the path stops.
double numeric_min_time(const Path& path, double v, double a, int n = 200000) {
  const double L = path.length(), ds = L / n;
  std::vector<double> cap(n + 1), kappa(n + 1), vel(n + 1);
  for (int i = 0; i <= n; ++i) {
    const double s = std::min(L, i * ds);
    const auto& e = path.elements()[path.element_at(s)];
    kappa[i] = std::abs(e.curvature_at(s - e.s0));
    cap[i] = kappa[i] > 0 ? std::min(v, std::sqrt(a / kappa[i])) : v;
  }
  for (std::size_t k = 1; k < path.elements().size(); ++k) {
    if (!path.stops_before(k)) continue;
    const int i = static_cast<int>(std::lround(path.elements()[k].s0 / ds));
    cap[std::clamp(i, 0, n)] = 0.0;
  }
  cap[0] = cap[n] = 0.0;
  auto tangential = [&](double w, double k) {
    const double an = w * w * k;
    return an >= a ? 0.0 : std::sqrt(a * a - an * an);
  };
  vel = cap;
  for (int i = 0; i < n; ++i)
    vel[i + 1] =
        std::min(vel[i + 1], std::sqrt(vel[i] * vel[i] + 2 * tangential(vel[i], kappa[i]) * ds));
  for (int i = n; i > 0; --i)
    vel[i - 1] =
        std::min(vel[i - 1], std::sqrt(vel[i] * vel[i] + 2 * tangential(vel[i], kappa[i]) * ds));
  double t = 0;
  for (int i = 0; i < n; ++i) t += 2 * ds / (vel[i] + vel[i + 1]);
  return t;
}

std::vector<Vec2> random_polyline(std::mt19937_64& rng, int via) {
  std::uniform_real_distribution<double> pos(-2000, 2000);
  std::vector<Vec2> pts;
  for (int i = 0; i < via; ++i) pts.push_back({pos(rng), pos(rng)});
  return pts;
}

/// From and to at heading 0 (translation alone sets the time), `via` random via points, a
/// blend radius in [radius, radius + spread).
TrajectoryRequest random_request(std::mt19937_64& rng, int via, double radius, double spread) {
  std::uniform_real_distribution<double> pos(-2000, 2000), u(0, 1);
  TrajectoryRequest r;
  r.from = {pos(rng), pos(rng), 0};
  r.to = {pos(rng), pos(rng), 0};
  r.via = random_polyline(rng, via);
  r.blend_radius = radius + spread * u(rng);
  return r;
}

}  // namespace

TEST(Multipoint, BlendsKeepVelocityContinuousAndLimitsHold) {
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> pos(-2000, 2000), ang(-4, 4), u(0, 1);
  for (int i = 0; i < 1500; ++i) {
    TrajectoryRequest r;
    r.from = {pos(rng), pos(rng), ang(rng)};
    r.to = {pos(rng), pos(rng), ang(rng)};
    r.via = random_polyline(rng, 1 + i % 6);
    r.blend_radius = i % 5 == 0 ? 0.0 : 20 + 400 * u(rng);
    if (i % 4 == 1)
      r.limits = {50 + 400 * u(rng), 50 + 400 * u(rng), 0.3 + 3 * u(rng), 0.3 + 3 * u(rng)};
    auto tr = plan_trajectory(r);
    ASSERT_TRUE(tr) << tr.error();
    const double T = tr->duration();
    const int n = 4000;
    const double dt = T / n;
    TrajectoryState prev = tr->at(0);
    for (int k = 1; k <= n; ++k) {
      const TrajectoryState s = tr->at(k * dt);
      ASSERT_LE(s.velocity.linear().norm(), r.limits.v * (1 + 1e-9));
      ASSERT_LE(s.acceleration.linear().norm(), r.limits.a * (1 + 1e-9)) << "incl. centripetal";
      ASSERT_LE(std::abs(s.velocity.omega), r.limits.omega * (1 + 1e-9));
      ASSERT_LE(std::abs(s.acceleration.omega), r.limits.alpha * (1 + 1e-9));
      // Continuity: the velocity vector (not only the speed) changes at most a * dt.
      ASSERT_LE((s.velocity.linear() - prev.velocity.linear()).norm(),
                r.limits.a * dt * (1 + 1e-6) + 1e-9)
          << "case " << i << " t=" << k * dt;
      ASSERT_LE((s.pose.position() - prev.pose.position()).norm(),
                r.limits.v * dt * (1 + 1e-6) + 1e-9);
      prev = s;
    }
    const TrajectoryState end = tr->at(T);
    ASSERT_EQ(end.pose.x, r.to.x);
    ASSERT_EQ(end.pose.y, r.to.y);
    ASSERT_NEAR(angle_diff(end.pose.phi, r.to.phi), 0.0, 1e-9);
    ASSERT_EQ(end.velocity, Twist2{});
    ASSERT_NEAR(tr->heading_profile().duration(), T, 1e-9 * T);
    ASSERT_NEAR(tr->path_profile().duration(), T, 1e-9 * T);
  }
}

TEST(Multipoint, NoStopAtBlendedViaPoints) {
  TrajectoryRequest r{{0, 0, 0}, {{1000, 0}, {1000, 1000}}, {0, 1000, 0}, {}};
  r.blend_radius = 150;
  auto tr = plan_trajectory(r);
  ASSERT_TRUE(tr);
  double min_speed_mid = 1e9;
  for (int k = 100; k <= 900; ++k) {
    min_speed_mid =
        std::min(min_speed_mid, tr->at(tr->duration() * k / 1000).velocity.linear().norm());
  }
  EXPECT_GT(min_speed_mid, 100.0);  // sqrt(150 * 150) = 150 mm/s in the blends
  // The path passes the corner at the blend arc's distance R (1/cos(45) - 1).
  double closest = 1e9;
  for (int k = 0; k <= 10000; ++k) {
    closest = std::min(closest,
                       (tr->at(tr->duration() * k / 10000).pose.position() - Vec2{1000, 0}).norm());
  }
  EXPECT_NEAR(closest, 150 * (std::sqrt(2.0) - 1), 0.5);
}

// A via point's own bound (e.g. a VDA 5050 node's allowedDeviationXY) holds on its corner
// alone, the lower of it and the common blend tolerance; from rest and from a moving start
// (the online planner's rest of the path), with arcs and with clothoids (jerk limits).
TEST(Multipoint, AViaPointsOwnToleranceBoundsItsCornerAlone) {
  std::mt19937_64 rng(5050);
  std::uniform_real_distribution<double> u(0, 1);
  int bounded_corners = 0;
  for (int i = 0; i < 300; ++i) {
    TrajectoryRequest r = random_request(rng, 1 + i % 5, 100, 500);
    r.blend_tolerance = i % 3 == 0 ? 0.0 : 10 + 60 * u(rng);
    if (i % 4 == 1) r.limits.jerk = 300 + 1000 * u(rng);
    for (std::size_t k = 0; k < r.via.size(); ++k)
      r.via_tolerance.push_back(k % 2 == 0 ? 1 + 20 * u(rng) : 0.0);
    if (i % 5 == 2) {  // moving at the start, towards the first via point
      const Vec2 d = r.via.front() - r.from.position();
      const Vec2 v = d * (0.5 * r.limits.v / d.norm());
      r.initial_velocity = {v.x, v.y, 0};
    }
    auto tr = plan_trajectory(r);
    ASSERT_TRUE(tr) << i << ": " << tr.error();
    const Path& path = tr->path();
    for (std::size_t k = 0; k < r.via.size(); ++k) {
      const double own = r.via_tolerance[k];
      const double bound = own > 0 && r.blend_tolerance > 0 ? std::min(own, r.blend_tolerance)
                                                            : std::max(own, r.blend_tolerance);
      if (bound <= 0) continue;
      double closest = 1e9;  // 400 samples per element: a sharp corner's arc is ~1 mm long
      for (const PathElement& e : path.elements())
        for (int j = 0; j <= 400; ++j)
          closest = std::min(closest, (e.point_at(e.length * j / 400) - r.via[k]).norm());
      ASSERT_LE(closest, bound + 1e-5) << "case " << i << " via " << k;
      bounded_corners += own > 0 ? 1 : 0;
    }
  }
  EXPECT_GT(bounded_corners, 300);
  // Checked: one bound per via point, each finite and >= 0.
  TrajectoryRequest bad{{0, 0, 0}, {{1000, 0}, {1000, 1000}}, {0, 1000, 0}, {}};
  bad.via_tolerance = {5.0};
  EXPECT_FALSE(plan_trajectory(bad));
  bad.via_tolerance = {5.0, -1.0};
  EXPECT_FALSE(plan_trajectory(bad));
  bad.via_tolerance = {5.0, NAN};
  EXPECT_FALSE(plan_trajectory(bad));
  bad.via_tolerance = {5.0, 0.0};
  EXPECT_TRUE(plan_trajectory(bad));
}

TEST(Multipoint, SharpCornersStopWhenBlendIsZero) {
  TrajectoryRequest r{{0, 0, 0}, {{1000, 0}}, {1000, 1000, 0}, {}};
  r.blend_radius = 0;
  auto tr = plan_trajectory(r);
  ASSERT_TRUE(tr);
  // Two rest-to-rest legs of 1000 mm.
  const double leg = 1000.0 / 200 + 200.0 / 150;
  EXPECT_NEAR(tr->duration(), 2 * leg, 1e-9);
  EXPECT_NEAR(tr->at(leg).velocity.linear().norm(), 0.0, 1e-9);
  EXPECT_NEAR(tr->at(leg).pose.x, 1000.0, 1e-6);
}

TEST(Multipoint, TimeOptimalWithinOnePercentOfNumericReference) {
  std::mt19937_64 rng(99);
  double worst = 0;
  for (int i = 0; i < 60; ++i) {
    TrajectoryRequest r = random_request(rng, 1 + i % 10, 50, 300);
    auto tr = plan_trajectory(r);
    ASSERT_TRUE(tr) << tr.error();
    const double ref = numeric_min_time(tr->path(), r.limits.v, r.limits.a);
    const double ratio = tr->duration() / ref;
    worst = std::max(worst, ratio);
    ASSERT_LE(ratio, 1.01) << "case " << i;
    ASSERT_GE(ratio, 0.999) << "faster than the reference: limits must be violated";
  }
  RecordProperty("worst_ratio", std::to_string(worst));
}

TEST(Multipoint, RotationBoundMultipointIsUniformlySlowed) {
  Limits lim;
  lim.omega = 0.2;
  lim.alpha = 0.1;
  TrajectoryRequest r{{0, 0, 0}, {{300, 0}}, {300, 300, 3.0}, lim};
  auto tr = plan_trajectory(r);
  ASSERT_TRUE(tr);
  EXPECT_GT(tr->rotation_optimum(), tr->translation_optimum());
  EXPECT_NEAR(tr->duration(), tr->rotation_optimum(), 1e-12);
  EXPECT_NEAR(tr->path_profile().duration(), tr->duration(), 1e-9);
}
