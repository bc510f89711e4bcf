#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "control/legacy_convention.hpp"
#include "core/angle.hpp"
#include "kinematics/mecanum.hpp"

using namespace mecanum;

TEST(Legacy, VendorNamedMotions) {
  // The vendor's named motions fix the meaning of RAD (DIGEST 3).
  const auto v = LegacyConvention::vendor();
  struct Case {
    const char* name;
    Twist2 body;
    double rad;
  };
  const Case cases[] = {
      {"setCarRight", {0, -100, 0}, 0.0},
      {"setCarUpperRight", {100, -100, 0}, kPi / 4},
      {"setCarAdvance", {100, 0, 0}, kPi / 2},
      {"setCarUpperLeft", {100, 100, 0}, 3 * kPi / 4},
      {"setCarLeft", {0, 100, 0}, kPi},
      {"setCarLowerLeft", {-100, 100, 0}, 5 * kPi / 4},
      {"setCarBackoff", {-100, 0, 0}, 3 * kPi / 2},
      {"setCarLowerRight", {-100, -100, 0}, 7 * kPi / 4},
  };
  for (const auto& c : cases) {
    const auto cmd = encode_legacy(v, c.body);
    EXPECT_NEAR(cmd.rad, c.rad, 1e-12) << c.name;
    EXPECT_EQ(cmd.speed, std::lround(std::hypot(c.body.vx, c.body.vy))) << c.name;
  }
  EXPECT_EQ(encode_legacy(v, {0, 0, 0.5}).omega, 0.5);  // setCarRotateLeft: omega > 0
}

TEST(Legacy, SpeedIsCappedByUniformScaling) {
  const auto v = LegacyConvention::vendor();
  const auto cmd = encode_legacy(v, {300, -400, 1.0});  // |v| = 500 -> scale 0.51
  EXPECT_EQ(cmd.speed, 255);
  EXPECT_NEAR(cmd.omega, 1.0 * 255 / 500, 1e-12);
  EXPECT_NEAR(cmd.rad, std::atan2(300, 400), 1e-12);  // direction unchanged
  EXPECT_EQ(encode_legacy(v, {0, 0, 0}).speed, 0);
}

TEST(Legacy, RoundTripWithinQuantisation) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-180, 180), w(-3, 3);
  for (const auto conv : {LegacyConvention::vendor(), LegacyConvention::thesis(),
                          LegacyConvention{false, true, 255}, LegacyConvention{true, true, 255}}) {
    for (int i = 0; i < 5000; ++i) {
      const Twist2 t{u(rng), u(rng), w(rng)};
      const auto cmd = encode_legacy(conv, t);
      ASSERT_GE(cmd.rad, 0.0);
      ASSERT_LT(cmd.rad, kTwoPi);
      const Twist2 back = decode_legacy(conv, cmd);
      ASSERT_NEAR(std::hypot(back.vx - t.vx, back.vy - t.vy), 0.0, 0.5 + 1e-9);  // SPEED integer
      ASSERT_NEAR(back.omega, t.omega, 1e-12);
      // Through the text line: 4 decimals cost at most 5e-5 rad of direction, and the
      // firmware's float parser (which the host uses) adds a few float ulps of 2 pi
      // (4.8e-7 each): 5e-5 + 2e-6.
      const auto parsed = parse_legacy_line(format_legacy_line(cmd) + "\n");
      ASSERT_TRUE(parsed) << parsed.error();
      ASSERT_EQ(parsed->speed, cmd.speed);
      ASSERT_NEAR(parsed->rad, cmd.rad, 5e-5 + 2e-6);
      ASSERT_NEAR(parsed->omega, cmd.omega, 5e-5 + 2e-6);
    }
  }
}

TEST(Legacy, ThesisPresetMirrorsTheLateralAxis) {
  // The thesis formula sends, for a motion to the vehicle's left, the angle the
  // vendor reads as "right" (DIGEST 5). Both presets agree on forward/back.
  const auto thesis = LegacyConvention::thesis(), vendor = LegacyConvention::vendor();
  EXPECT_NEAR(encode_legacy(thesis, {0, 100, 0}).rad, 0.0, 1e-12);
  EXPECT_NEAR(encode_legacy(vendor, {0, 100, 0}).rad, kPi, 1e-12);
  EXPECT_NEAR(encode_legacy(thesis, {100, 0, 0}).rad, kPi / 2, 1e-12);
  EXPECT_NEAR(encode_legacy(thesis, {-100, 0, 0}).rad, 3 * kPi / 2, 1e-12);
  const Twist2 t = decode_legacy(thesis, {200, 0.0, 0.1});
  EXPECT_NEAR(t.vy, 200.0, 1e-12);
  EXPECT_EQ(t.omega, 0.1);
}

TEST(Legacy, DecodedLineDrivesTheVendorWheelsLikeSetCarMove) {
  const MecanumConfig nexus = MecanumConfig::nexus_vendor();
  const auto parsed = parse_legacy_line("200:1.5708:0.0000");
  ASSERT_TRUE(parsed);
  ASSERT_NEAR(parsed->rad, 1.5708, 1e-6);  // parsed as the firmware does, in float
  const auto wheels = inverse_kinematics(nexus, decode_legacy(LegacyConvention::vendor(), *parsed));
  // The vendor's setCarMove: forward component sin(rad), rightward cos(rad).
  const double s = 200 * std::sin(parsed->rad), c = 200 * std::cos(parsed->rad);
  EXPECT_NEAR(wheels[0], s + c, 1e-9);     // UL
  EXPECT_NEAR(wheels[1], s - c, 1e-9);     // LL
  EXPECT_NEAR(wheels[2], -(s + c), 1e-9);  // LR
  EXPECT_NEAR(wheels[3], -(s - c), 1e-9);  // UR
}

TEST(Legacy, ParserRejectsBadLines) {
  for (const char* bad :
       {"", "200", "200:1.5", "200:1.5:0:1", "abc:1:0", "200:x:0", "200:1.5:", ":1.5:0", "256:0:0",
        "-1:0:0", "200:nan:0", "200:1:inf", "20 0:1:0", "200:1.5:0.0junk", "2.5:1:0", "200::0",
        // The firmware refuses exponents and |RAD|, |OMEGA| > 100; so does the host now.
        "200:1e-3:0", "200:101:0", "200:0:-100.5", "200:1.5:0*00", "1234567890:0:0"}) {
    const auto r = parse_legacy_line(bad);
    EXPECT_FALSE(r) << "accepted '" << bad << "'";
    EXPECT_FALSE(r.error().empty());
  }
  const auto ok = parse_legacy_line("+255:6.2831:-3.5\r\n");
  ASSERT_TRUE(ok) << ok.error();
  EXPECT_EQ(ok->speed, 255);
  EXPECT_DOUBLE_EQ(ok->omega, -3.5);
}
