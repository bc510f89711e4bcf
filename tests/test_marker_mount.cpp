#include <gtest/gtest.h>

#include <random>

#include "control/marker_mount.hpp"

using namespace mecanum;

TEST(MarkerMount, ThesisSetUpIsIdentity) {
  const MarkerMount m;  // small marker ahead of the large one, large one at the centre
  const Pose2 body{120, -40, 0.7};
  EXPECT_EQ(vehicle_pose_from_body(m, body), body);
}

TEST(MarkerMount, HeadingAndPositionOffsets) {
  MarkerMount m;
  m.heading_offset = kPi / 2;        // marker axis points to the vehicle's left
  m.large_marker_offset = {-80, 0};  // large marker 80 mm behind the centre
  // Vehicle at the origin facing world +x: marker axis points to world +y.
  const Pose2 body{-80, 0, kPi / 2};
  const Pose2 v = vehicle_pose_from_body(m, body);
  EXPECT_NEAR(v.x, 0.0, 1e-12);
  EXPECT_NEAR(v.y, 0.0, 1e-12);
  EXPECT_NEAR(v.phi, 0.0, 1e-15);
}

TEST(MarkerMount, RoundTrip) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-2000, 2000), a(-kPi, kPi), o(-200, 200);
  for (int i = 0; i < 5000; ++i) {
    const MarkerMount m{a(rng), {o(rng), o(rng)}};
    const Pose2 vehicle{u(rng), u(rng), a(rng)};
    const Pose2 back = vehicle_pose_from_body(m, body_pose_from_vehicle(m, vehicle));
    ASSERT_NEAR(back.x, vehicle.x, 1e-9);
    ASSERT_NEAR(back.y, vehicle.y, 1e-9);
    ASSERT_NEAR(angle_diff(back.phi, vehicle.phi), 0.0, 1e-12);
  }
}
