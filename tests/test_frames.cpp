#include <gtest/gtest.h>

#include <random>

#include "core/frames.hpp"

using namespace mecanum;

TEST(Frames, VehicleFacingLeftSeesWorldXOnItsRight) {
  const Pose2 p{100, 200, kPi / 2};
  const Vec2 v = world_to_vehicle_dir(p, {1, 0});
  EXPECT_NEAR(v.x, 0.0, 1e-15);
  EXPECT_NEAR(v.y, -1.0, 1e-15);  // world +x is the vehicle's right (-y)
  const Vec2 q = world_to_vehicle_point(p, {100, 300});
  EXPECT_NEAR(q.x, 100.0, 1e-12);  // 100 mm ahead
  EXPECT_NEAR(q.y, 0.0, 1e-12);
}

TEST(Frames, RoundTripsAreIdentity) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-5000, 5000), a(-10, 10);
  for (int i = 0; i < 5000; ++i) {
    const Pose2 p{u(rng), u(rng), a(rng)};
    const Vec2 w{u(rng), u(rng)};
    const Vec2 back = vehicle_to_world_point(p, world_to_vehicle_point(p, w));
    ASSERT_NEAR(back.x, w.x, 1e-9);
    ASSERT_NEAR(back.y, w.y, 1e-9);
    const Twist2 t{u(rng), u(rng), a(rng)};
    const Twist2 tb = vehicle_to_world(p, world_to_vehicle(p, t));
    ASSERT_NEAR(tb.vx, t.vx, 1e-9);
    ASSERT_NEAR(tb.vy, t.vy, 1e-9);
    ASSERT_EQ(tb.omega, t.omega);
    const Pose2 id = compose(inverse(p), p);
    ASSERT_NEAR(id.x, 0.0, 1e-9);
    ASSERT_NEAR(id.y, 0.0, 1e-9);
    ASSERT_NEAR(id.phi, 0.0, 1e-12);
  }
}

TEST(Frames, IntegrateArcMatchesFineEulerSteps) {
  const Pose2 p0{10, -20, 0.3};
  const Twist2 body{150, -40, 0.8};
  const double T = 1.7;
  Pose2 fine = p0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const Twist2 w = vehicle_to_world(fine, body);
    fine = {fine.x + w.vx * T / n, fine.y + w.vy * T / n, fine.phi + w.omega * T / n};
  }
  const Pose2 exact = integrate(p0, body, T);
  EXPECT_NEAR(exact.x, fine.x, 0.01);
  EXPECT_NEAR(exact.y, fine.y, 0.01);
  EXPECT_NEAR(exact.phi, p0.phi + 0.8 * T, 1e-12);
  // Pure translation, including the omega -> 0 limit.
  const Pose2 s = integrate({0, 0, kPi / 2}, {100, 0, 0}, 2.0);
  EXPECT_NEAR(s.x, 0.0, 1e-12);
  EXPECT_NEAR(s.y, 200.0, 1e-12);
}
