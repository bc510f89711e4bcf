#include <gtest/gtest.h>

#include <random>

#include "core/angle.hpp"

using namespace mecanum;

TEST(Angle, WrapKeepsValuesInsideRange) {
  EXPECT_DOUBLE_EQ(wrap_angle(0.0), 0.0);
  EXPECT_DOUBLE_EQ(wrap_angle(1.0), 1.0);
  EXPECT_DOUBLE_EQ(wrap_angle(-1.0), -1.0);
}

TEST(Angle, WrapAtPlusMinusPiGivesPlusPi) {
  EXPECT_DOUBLE_EQ(wrap_angle(kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_angle(-kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_angle(3 * kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_angle(-3 * kPi), kPi);
  EXPECT_NEAR(wrap_angle(kPi + 1e-9), -kPi + 1e-9, 1e-15);
  EXPECT_NEAR(wrap_angle(-kPi + 1e-9), -kPi + 1e-9, 1e-15);
}

TEST(Angle, WrapLargeAnglesUpTo100Rad) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> base(-kPi + 1e-6, kPi);
  std::uniform_int_distribution<int> turns(-15, 15);  // |a| up to ~100 rad
  for (int i = 0; i < 10000; ++i) {
    const double a = base(rng);
    const double big = a + turns(rng) * kTwoPi;
    const double w = wrap_angle(big);
    ASSERT_GT(w, -kPi);
    ASSERT_LE(w, kPi);
    ASSERT_NEAR(w, a, 1e-13) << big;
  }
  EXPECT_NEAR(wrap_angle(100.0), 100.0 - 32 * kPi, 1e-13);
  EXPECT_NEAR(wrap_angle(-100.0), -100.0 + 32 * kPi, 1e-13);
}

TEST(Angle, DiffIsShortestWay) {
  EXPECT_NEAR(angle_diff(0.1, -0.1), 0.2, 1e-15);
  EXPECT_NEAR(angle_diff(-3.0, 3.0), kTwoPi - 6.0, 1e-15);  // across +-pi, not -6 rad
  EXPECT_NEAR(angle_diff(3.0, -3.0), 6.0 - kTwoPi, 1e-15);
  EXPECT_NEAR(angle_diff(100.0, 0.0), wrap_angle(100.0), 1e-15);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-100.0, 100.0);
  for (int i = 0; i < 10000; ++i) {
    const double a = u(rng), b = u(rng);
    const double d = angle_diff(a, b);
    ASSERT_LE(std::abs(d), kPi);
    ASSERT_NEAR(wrap_angle(b + d), wrap_angle(a), 1e-12);
  }
}

TEST(Angle, WrapPositive) {
  EXPECT_DOUBLE_EQ(wrap_angle_positive(-kPi / 2), 1.5 * kPi);
  EXPECT_DOUBLE_EQ(wrap_angle_positive(kTwoPi), 0.0);
  EXPECT_GE(wrap_angle_positive(-1e-300), 0.0);
  EXPECT_LT(wrap_angle_positive(-1e-300), kTwoPi);
}
