#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "control/pose_controller.hpp"
#include "core/angle.hpp"
#include "core/frames.hpp"

using namespace mecanum;

TEST(PoseController, ZeroAtTheReference) {
  const PoseControllerGains g;
  const MecanumConfig k;
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-2000, 2000), a(-20, 20);
  for (int i = 0; i < 1000; ++i) {
    const Pose2 p{u(rng), u(rng), a(rng)};
    // Same heading up to whole turns: still zero.
    const Pose2 ref{p.x, p.y, p.phi + 2 * kPi * std::round(a(rng))};
    const auto cmd = pose_control(g, k, {ref, {}}, p);
    ASSERT_NEAR(cmd.body.vx, 0.0, 1e-12);
    ASSERT_NEAR(cmd.body.vy, 0.0, 1e-12);
    ASSERT_NEAR(cmd.body.omega, 0.0, 1e-9);
    ASSERT_EQ(cmd.saturation, 1.0);
  }
}

TEST(PoseController, FeedForwardIsRotatedIntoTheVehicleFrame) {
  const PoseControllerGains g;
  const MecanumConfig k;
  const Twist2 ff{100, 0, 0.2};  // world: move along +x
  struct Case {
    double phi;
    double vx, vy;  // expected body components
  };
  const double h = std::sqrt(0.5) * 100;
  const Case cases[] = {{0, 100, 0}, {kPi / 2, 0, -100}, {kPi, -100, 0}, {-3 * kPi / 4, -h, h}};
  for (const auto& c : cases) {
    const Pose2 p{500, -300, c.phi};
    const auto cmd = pose_control(g, k, {p, ff}, p);
    EXPECT_NEAR(cmd.body.vx, c.vx, 1e-12) << c.phi;
    EXPECT_NEAR(cmd.body.vy, c.vy, 1e-12) << c.phi;
    EXPECT_NEAR(cmd.body.omega, 0.2, 1e-15);
  }
}

TEST(PoseController, ProportionalFeedbackOnWrappedError) {
  const PoseControllerGains g{1.2, 0.7};
  const MecanumConfig k;
  // Vehicle facing world +y, reference 100 mm to world +x (its right), heading
  // -3 rad vs 3 rad: the short way is +0.283 rad, not -6 rad.
  const Pose2 p{0, 0, 3.0};
  const Reference ref{{100, 0, -3.0}, {}};
  const auto cmd = pose_control(g, k, ref, p);
  const Vec2 world = vehicle_to_world_dir(p, cmd.body.linear());
  EXPECT_NEAR(world.x, 120.0, 1e-9);
  EXPECT_NEAR(world.y, 0.0, 1e-9);
  EXPECT_NEAR(cmd.body.omega, 0.7 * (kTwoPi - 6.0), 1e-12);
}

TEST(PoseController, SaturatesUniformly) {
  const PoseControllerGains g;
  const MecanumConfig k;
  const Pose2 p{0, 0, 0.4};
  // Far away: the translation alone would ask > 600 mm/s, so all of it is cut alike.
  const Reference ref{{3000, 1000, 2.0}, {}};
  const auto cmd = pose_control(g, k, ref, p);
  EXPECT_LT(cmd.saturation, 1.0);
  double peak = 0;
  for (double w : inverse_kinematics(k, cmd.body)) peak = std::max(peak, std::abs(w));
  EXPECT_NEAR(peak, k.wheel_limit, 1e-9);
  const Vec2 world = vehicle_to_world_dir(p, cmd.body.linear());
  EXPECT_NEAR(std::atan2(world.y, world.x), std::atan2(1000.0, 3000.0), 1e-12);
}

TEST(PoseController, ConvergesOnAKinematicVehicle) {
  // Closed loop on an ideal vehicle: the P loop must bring it to rest at the goal.
  const PoseControllerGains g;
  const MecanumConfig k;
  Pose2 p{-400, 250, 2.5};
  const Reference ref{{300, -100, -2.0}, {}};
  for (int i = 0; i < 2000; ++i) p = integrate(p, pose_control(g, k, ref, p).body, 0.01);
  EXPECT_NEAR(p.x, 300, 0.01);
  EXPECT_NEAR(p.y, -100, 0.01);
  EXPECT_NEAR(angle_diff(p.phi, -2.0), 0.0, 1e-4);
}

TEST(PoseController, TheTurnGivesWayToTheTranslation) {
  // 400 mm/s along the vehicle's x plus a turn of 1.5 rad/s (450 mm/s of
  // wheel surface over la + lb = 300 mm): together 850 > 600. The translation is kept,
  // the turn cut to what is left (200 mm/s of surface: 0.667 rad/s).
  PoseControllerGains g;
  g.kp = 0;
  g.kphi = 0;
  const MecanumConfig k;
  const Pose2 p{0, 0, 0};
  const Reference ref{p, {400, 0, 1.5}};
  const auto cmd = pose_control(g, k, ref, p);
  EXPECT_NEAR(cmd.body.vx, 400.0, 1e-9);
  EXPECT_NEAR(cmd.body.vy, 0.0, 1e-9);
  EXPECT_NEAR(cmd.body.omega, 200.0 / 300.0, 1e-9);
  EXPECT_DOUBLE_EQ(cmd.saturation, 1.0);
  EXPECT_NEAR(cmd.rotation, (200.0 / 300.0) / 1.5, 1e-9);
  double peak = 0;
  for (double w : inverse_kinematics(k, cmd.body)) peak = std::max(peak, std::abs(w));
  EXPECT_NEAR(peak, k.wheel_limit, 1e-9);
}
