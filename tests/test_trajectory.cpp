#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/angle.hpp"
#include "trajectory/trajectory.hpp"

using namespace mecanum;

namespace {

double trapezoid_optimum(double d, double v, double a) {
  d = std::abs(d);
  return d >= v * v / a ? d / v + v / a : 2.0 * std::sqrt(d / a);
}

struct Scan {
  double max_speed = 0, max_acc = 0, max_omega = 0, max_alpha = 0;
  double max_line_dev = 0, max_dv = 0, max_dphi = 0;
};

/// Samples the trajectory densely, checking limits and continuity.
Scan scan(const Trajectory& tr, const Pose2& from, const Pose2& to, int n = 3000) {
  Scan s;
  const double T = tr.duration();
  const Vec2 a = from.position(), d = to.position() - from.position();
  const double len = d.norm();
  TrajectoryState prev = tr.at(0);
  for (int i = 0; i <= n; ++i) {
    const TrajectoryState st = tr.at(T * i / n);
    s.max_speed = std::max(s.max_speed, st.velocity.linear().norm());
    s.max_acc = std::max(s.max_acc, st.acceleration.linear().norm());
    s.max_omega = std::max(s.max_omega, std::abs(st.velocity.omega));
    s.max_alpha = std::max(s.max_alpha, std::abs(st.acceleration.omega));
    if (len > 0) {
      s.max_line_dev = std::max(s.max_line_dev, std::abs(d.cross(st.pose.position() - a)) / len);
    }
    s.max_dv = std::max(s.max_dv, (st.velocity.linear() - prev.velocity.linear()).norm());
    s.max_dphi = std::max(s.max_dphi, std::abs(st.pose.phi - prev.pose.phi));
    prev = st;
  }
  return s;
}

}  // namespace

TEST(Trajectory, PointToPointPropertiesOverRandomCases) {
  std::mt19937_64 rng(4242);
  std::uniform_real_distribution<double> pos(-3000, 3000), ang(-12, 12), u(0, 1);
  int rotation_bound = 0, translation_bound = 0;
  for (int i = 0; i < 3000; ++i) {
    Limits lim;
    if (i % 3 == 1)
      lim = {50 + 500 * u(rng), 50 + 500 * u(rng), 0.5 + 5 * u(rng), 0.5 + 5 * u(rng)};
    Pose2 from{pos(rng), pos(rng), ang(rng)}, to{pos(rng), pos(rng), ang(rng)};
    if (i % 11 == 0) to = {from.x, from.y, to.phi};               // pure rotation
    if (i % 13 == 0) to = {to.x, to.y, from.phi + 2 * kPi};       // no net rotation
    if (i % 17 == 0) to = {from.x + 3 * u(rng), from.y, to.phi};  // very short move
    auto tr = plan_trajectory({from, {}, to, lim});
    ASSERT_TRUE(tr) << tr.error();
    const double len = (to.position() - from.position()).norm();
    const double dphi = angle_diff(to.phi, from.phi);
    const double t_opt = std::max(trapezoid_optimum(len, lim.v, lim.a),
                                  trapezoid_optimum(dphi, lim.omega, lim.alpha));
    ASSERT_NEAR(tr->duration(), t_opt, 1e-9 * t_opt + 1e-15) << i;
    (tr->translation_optimum() >= tr->rotation_optimum() ? translation_bound : rotation_bound)++;
    // Both parts end together at the duration.
    ASSERT_NEAR(tr->path_profile().duration(), tr->duration(), 1e-9 * tr->duration() + 1e-15);
    ASSERT_NEAR(tr->heading_profile().duration(), tr->duration(), 1e-9 * tr->duration() + 1e-15);
    const Scan s = scan(*tr, from, to);
    ASSERT_LE(s.max_speed, lim.v * (1 + 1e-9));
    ASSERT_LE(s.max_acc, lim.a * (1 + 1e-9));
    ASSERT_LE(s.max_omega, lim.omega * (1 + 1e-9));
    ASSERT_LE(s.max_alpha, lim.alpha * (1 + 1e-9));
    ASSERT_LE(s.max_line_dev, 1e-6);
    ASSERT_LE(s.max_dv, lim.a * tr->duration() / 3000 * (1 + 1e-6) + 1e-9);
    const TrajectoryState end = tr->at(tr->duration());
    ASSERT_EQ(end.pose.x, to.x);
    ASSERT_EQ(end.pose.y, to.y);
    ASSERT_NEAR(end.pose.phi, from.phi + dphi, 1e-12);  // the short way, unwrapped
    ASSERT_NEAR(angle_diff(end.pose.phi, to.phi), 0.0, 1e-9);
    ASSERT_EQ(end.velocity, Twist2{});
    ASSERT_EQ(tr->at(tr->duration() + 5).pose, end.pose);  // clamped after the end
    ASSERT_EQ(tr->at(-1).pose.x, from.x);                  // and before the start
  }
  EXPECT_GT(rotation_bound, 100);  // both synchronisation directions were exercised
  EXPECT_GT(translation_bound, 100);
}

TEST(Trajectory, AngleWrapTurnsTheShortWay) {
  auto tr = plan_trajectory({{0, 0, 3.0}, {}, {0, 0, -3.0}, {}});
  ASSERT_TRUE(tr);
  EXPECT_NEAR(tr->at(tr->duration()).pose.phi, 3.0 + (kTwoPi - 6.0), 1e-12);
  EXPECT_GT(tr->at(tr->duration() / 2).velocity.omega, 0.0);
}

TEST(Trajectory, ZeroMoveIsZeroDuration) {
  auto tr = plan_trajectory({{5, 6, 1}, {}, {5, 6, 1}, {}});
  ASSERT_TRUE(tr);
  EXPECT_EQ(tr->duration(), 0.0);
  EXPECT_EQ(tr->at(0).pose, (Pose2{5, 6, 1}));
}

TEST(Trajectory, RejectsBadInput) {
  EXPECT_FALSE(plan_trajectory({{NAN, 0, 0}, {}, {1, 0, 0}, {}}));
  Limits bad;
  bad.a = 0;
  EXPECT_FALSE(plan_trajectory({{0, 0, 0}, {}, {1, 0, 0}, bad}));
  bad = {};
  bad.jerk = -1;
  EXPECT_FALSE(plan_trajectory({{0, 0, 0}, {}, {1, 0, 0}, bad}));
  TrajectoryRequest r{{0, 0, 0}, {{100, 100}}, {200, 0, 0}, {}};
  r.blend_radius = -5;
  EXPECT_FALSE(plan_trajectory(r));
}
