#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/angle.hpp"
#include "kinematics/mecanum.hpp"

using namespace mecanum;

namespace {

std::vector<MecanumConfig> configs() {
  MecanumConfig odd;  // a differently shaped vehicle with a scrambled, partly mirrored wiring
  odd.half_base = 210;
  odd.half_span = 95;
  odd.order = {mecanum_fw::kRearRight, mecanum_fw::kFrontLeft, mecanum_fw::kFrontRight,
               mecanum_fw::kRearLeft};
  odd.sign = {-1, 1, -1, 1};
  return {MecanumConfig{}, MecanumConfig::nexus_vendor(), odd};
}

}  // namespace

TEST(Mecanum, PureMotionsDriveTheExpectedWheels) {
  const MecanumConfig cfg;  // channels FL, FR, RL, RR
  const auto fwd = inverse_kinematics(cfg, {100, 0, 0});
  for (double w : fwd) EXPECT_DOUBLE_EQ(w, 100.0);
  const auto left = inverse_kinematics(cfg, {0, 100, 0});  // strafe left
  EXPECT_DOUBLE_EQ(left[0], -100.0);
  EXPECT_DOUBLE_EQ(left[1], 100.0);
  EXPECT_DOUBLE_EQ(left[2], 100.0);
  EXPECT_DOUBLE_EQ(left[3], -100.0);
  const auto ccw = inverse_kinematics(cfg, {0, 0, 1.0});  // left wheels back, right forward
  EXPECT_DOUBLE_EQ(ccw[0], -300.0);
  EXPECT_DOUBLE_EQ(ccw[1], 300.0);
  EXPECT_DOUBLE_EQ(ccw[2], -300.0);
  EXPECT_DOUBLE_EQ(ccw[3], 300.0);
}

TEST(Mecanum, InverseForwardRoundTrip) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> v(-800, 800), w(-6, 6);
  for (const auto& cfg : configs()) {
    ASSERT_EQ(cfg.validate(), "");
    for (int i = 0; i < 10000; ++i) {
      const Twist2 t{v(rng), v(rng), w(rng)};
      const Twist2 b = forward_kinematics(cfg, inverse_kinematics(cfg, t));
      const auto w1 = inverse_kinematics(cfg, t);
      const auto w2 = inverse_kinematics(cfg, b);
      for (int k = 0; k < 4; ++k) ASSERT_NEAR(w1[k], w2[k], 1e-9);
      ASSERT_NEAR(b.vx, t.vx, 1e-9);
      ASSERT_NEAR(b.vy, t.vy, 1e-9);
      ASSERT_NEAR(b.omega, t.omega, 1e-12);
    }
  }
}

TEST(Mecanum, ForwardIsLeastSquaresForInconsistentWheels) {
  // One wheel slipping: the result must minimise the squared wheel residual,
  // so any perturbation of the twist must not reduce it.
  const MecanumConfig cfg;
  const WheelSpeeds measured{100, 100, 100, 60};
  const Twist2 t = forward_kinematics(cfg, measured);
  auto residual = [&](const Twist2& x) {
    const auto w = inverse_kinematics(cfg, x);
    double r = 0;
    for (int k = 0; k < 4; ++k) r += (w[k] - measured[k]) * (w[k] - measured[k]);
    return r;
  };
  const double r0 = residual(t);
  for (const Twist2 d : {Twist2{1e-3, 0, 0}, Twist2{0, 1e-3, 0}, Twist2{0, 0, 1e-6},
                         Twist2{-1e-3, 0, 0}, Twist2{0, -1e-3, 0}, Twist2{0, 0, -1e-6}}) {
    EXPECT_GT(residual(t + d), r0);
  }
}

TEST(Mecanum, SaturationKeepsDirectionAndRespectsLimit) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> v(-2000, 2000), w(-10, 10);
  for (const auto& cfg : configs()) {
    for (int i = 0; i < 10000; ++i) {
      const Twist2 t{v(rng), v(rng), w(rng)};
      const Twist2 s = saturate(cfg, t);
      double peak = 0;
      for (double wheel : inverse_kinematics(cfg, s)) peak = std::max(peak, std::abs(wheel));
      ASSERT_LE(peak, cfg.wheel_limit * (1 + 1e-12));
      const double scale = saturation_scale(cfg, t);
      ASSERT_GT(scale, 0.0);
      ASSERT_LE(scale, 1.0);
      if (scale < 1.0) {
        ASSERT_NEAR(peak, cfg.wheel_limit, 1e-9);  // uses the full limit
      }
      ASSERT_LE(std::abs(angle_diff(std::atan2(s.vy, s.vx), std::atan2(t.vy, t.vx))), 1e-12);
      ASSERT_NEAR(s.omega * t.vx, t.omega * s.vx, 1e-9 * std::abs(t.omega * t.vx) + 1e-12);
    }
  }
}

TEST(Mecanum, SaturationLeavesFeasibleTwistsAlone) {
  const MecanumConfig cfg;
  const Twist2 t{200, -100, 0.5};  // peak wheel 200 + 100 + 150 = 450 < 600
  EXPECT_EQ(saturate(cfg, t), t);
  EXPECT_EQ(saturation_scale(cfg, {400, 100, 1.0 / 3.0}), 1.0);  // exactly 600
  EXPECT_EQ(saturation_scale(cfg, {NAN, 0, 0}), 0.0);            // garbage stops
}

TEST(Mecanum, ReproducesVendorSetCarMove) {
  // Omni4WD::setCarMove(speedMMPS, rad, omega), W = WHEELSPAN = 300 (DIGEST 4):
  //   UL = s sin + s cos - wW,  LL = s sin - s cos - wW,
  //   LR = -(s sin + s cos + wW),  UR = -(s sin - s cos + wW)
  // with rad from the vehicle's right side (pi/2 ahead): vx = s sin, vy = -s cos.
  const MecanumConfig cfg = MecanumConfig::nexus_vendor();
  struct Case {
    double s, rad, w;
  };
  const Case cases[] = {
      {200, kPi / 2, 0},     {200, 0, 0}, {150, kPi, 0}, {100, 3 * kPi / 2, 0}, {255, kPi / 4, 0},
      {120, 5 * kPi / 4, 0}, {0, 0, 0.5}, {0, 0, -1.2},  {180, 1.5783, 0.3},    {90, 2.5, -0.7}};
  for (const auto& c : cases) {
    const double W = 300;
    const double ss = c.s * std::sin(c.rad), sc = c.s * std::cos(c.rad);
    const double ul = ss + sc - c.w * W, ll = ss - sc - c.w * W;
    const double lr = -(ss + sc + c.w * W), ur = -(ss - sc + c.w * W);
    const auto wheels = inverse_kinematics(cfg, {ss, -sc, c.w});
    EXPECT_NEAR(wheels[0], ul, 1e-9) << c.s << " " << c.rad << " " << c.w;
    EXPECT_NEAR(wheels[1], ll, 1e-9);
    EXPECT_NEAR(wheels[2], lr, 1e-9);
    EXPECT_NEAR(wheels[3], ur, 1e-9);
  }
}

TEST(Mecanum, ValidateRejectsBadConfigs) {
  MecanumConfig c;
  c.half_base = 0;
  EXPECT_NE(c.validate(), "");
  c = {};
  c.wheel_limit = NAN;
  EXPECT_NE(c.validate(), "");
  c = {};
  c.order[1] = mecanum_fw::kFrontLeft;
  EXPECT_NE(c.validate(), "");
  c = {};
  c.sign[2] = 0;
  EXPECT_NE(c.validate(), "");
}
