// One source of truth for the vehicle: the host's view (MecanumConfig, the
// legacy decoder) is built from the firmware's portable core, and these
// properties check that the two sides compute the same thing:
//  - the host's MecanumConfig from the firmware's Settings, for every wiring;
//  - the firmware's fixed-point control-tick kinematics against the host's
//    real-valued inverse kinematics, for all 24 wheel orders x 16 mirror masks;
//  - random (fuzzed) legacy lines: the host's parser and the firmware core
//    (fed the line byte by byte, as over the radio) accept and reject the same
//    lines, and the twist the core commands is the one the host decodes.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <string>

#include "control/legacy_convention.hpp"
#include "firmware/fw_harness.hpp"
#include "kinematics/mecanum.hpp"
#include "mecanum_kinematics.h"
#include "settings.h"
#include "sweep.hpp"

using namespace mecanum;

namespace {

/// All 24 permutations of the four wheels, in the `$13` digit form (channel 1 first).
std::vector<std::array<uint8_t, 4>> wheel_orders() {
  std::array<uint8_t, 4> p{0, 1, 2, 3};
  std::vector<std::array<uint8_t, 4>> all;
  do all.push_back(p);
  while (std::next_permutation(p.begin(), p.end()));
  return all;
}

uint16_t order_setting(const std::array<uint8_t, 4>& p) {
  return static_cast<uint16_t>(p[0] * 1000 + p[1] * 100 + p[2] * 10 + p[3]);
}

/// Factory settings with the wiring changed through the firmware's own `$13` / `$14` path.
mecanum_fw::Settings wired(const std::array<uint8_t, 4>& order, int mask) {
  mecanum_fw::Settings s;
  mecanum_fw::settings_defaults(s);
  EXPECT_TRUE(mecanum_fw::setting_set(s, 13, order_setting(order)));
  EXPECT_TRUE(mecanum_fw::setting_set(s, 14, static_cast<float>(mask)));
  return s;
}

/// The firmware's wheel-loop unit per mm/s (VehicleCore::apply_settings): Q8 encoder counts
/// per 10 ms tick. Restated here from its definition, counts/mm * dt * 256.
double q_per_mmps(const mecanum_fw::Settings& s) {
  return s.counts_per_rev / (3.14159265358979 * s.wheel_diameter) * (mecanum_fw::kTickMs * 1e-3) *
         256.0;
}

}  // namespace

TEST(VehicleTruth, HostConfigIsTheFirmwareWiringForEveryOrderAndMask) {
  for (const auto& order : wheel_orders()) {
    for (int mask = 0; mask < 16; ++mask) {
      const auto s = wired(order, mask);
      const auto cfg = mecanum_config(s);
      ASSERT_TRUE(cfg) << cfg.error();
      for (int i = 0; i < 4; ++i) {
        EXPECT_EQ(cfg->order[i], order[i]) << "channel " << i;
        EXPECT_EQ(cfg->sign[i], (mask >> i) & 1 ? -1 : 1) << "channel " << i;
      }
      EXPECT_EQ(cfg->half_base, s.half_base);
      EXPECT_EQ(cfg->half_span, s.half_span);
      EXPECT_EQ(cfg->wheel_diameter, s.wheel_diameter);
      EXPECT_EQ(cfg->wheel_limit, s.wheel_limit);
    }
  }
}

TEST(VehicleTruth, VendorPresetIsTheFirmwareFactoryWiring) {
  // DIGEST section 4: motors 1..4 = upper-left, lower-left, lower-right, upper-right, the right
  // side mirrored. Written out here, independently of settings_defaults.
  const MecanumConfig v = MecanumConfig::nexus_vendor();
  EXPECT_EQ(v.order[0], mecanum_fw::kFrontLeft);
  EXPECT_EQ(v.order[1], mecanum_fw::kRearLeft);
  EXPECT_EQ(v.order[2], mecanum_fw::kRearRight);
  EXPECT_EQ(v.order[3], mecanum_fw::kFrontRight);
  EXPECT_EQ(v.sign, (std::array<int, 4>{1, 1, -1, -1}));
}

TEST(VehicleTruth, SettingsNamingAWheelTwiceAreRefusedOnBothSides) {
  mecanum_fw::Settings s;
  mecanum_fw::settings_defaults(s);
  EXPECT_FALSE(mecanum_fw::setting_set(s, 13, 11));  // 0011: FL twice, FR twice
  s.channel_order = 1123;                            // a raw record (e.g. a corrupted EEPROM)
  EXPECT_FALSE(mecanum_config(s));
}

// The control tick drives each channel with the fixed-point twist (vx, vy, L omega) rounded to
// the wheel-loop unit q (set_target: lroundf(v * q)). Each channel setpoint is +-vx +- vy +- L w
// of those rounded integers, exactly, so it differs from q times the host's real-valued wheel
// speed by at most 3 x 0.5 = 1.5 units, plus the float rounding of the products v * q (a few
// float ulps of |v q| <= 2^17: < 0.05). Bound: 1.55 units, 0.062 mm/s with the factory q = 25.0.
TEST(VehicleTruth, FixedPointKinematicsEqualHostInverseKinematics) {
  std::mt19937_64 rng(20261214);
  std::uniform_real_distribution<double> lin(-mecanum_fw::kMaxLinear, mecanum_fw::kMaxLinear);
  std::uniform_real_distribution<double> rot(-10.0, 10.0);
  const int twists = mecanum::testing::sweep(2000);
  double worst = 0;
  for (const auto& order : wheel_orders()) {
    for (int mask = 0; mask < 16; ++mask) {
      const auto s = wired(order, mask);
      const auto cfg = mecanum_config(s);
      ASSERT_TRUE(cfg) << cfg.error();
      uint8_t wheel[4];
      int8_t sign[4];
      ASSERT_TRUE(mecanum_fw::settings_channels(s, wheel, sign));
      const float q = static_cast<float>(q_per_mmps(s)), l = s.half_base + s.half_span;
      for (int k = 0; k < twists; ++k) {
        const Twist2 t{lin(rng), lin(rng), rot(rng)};
        const auto fvx = static_cast<float>(t.vx), fvy = static_cast<float>(t.vy),
                   fw = static_cast<float>(t.omega);
        int32_t fixed[4];
        mecanum_fw::mecanum_inverse_fixed(wheel, sign, static_cast<int32_t>(lroundf(fvx * q)),
                                          static_cast<int32_t>(lroundf(fvy * q)),
                                          static_cast<int32_t>(lroundf(fw * l * q)), fixed);
        const auto host = inverse_kinematics(*cfg, t);
        for (int i = 0; i < 4; ++i) {
          const double err = std::abs(fixed[i] - host[i] * q);
          worst = std::max(worst, err);
          ASSERT_LE(err, 1.55) << "order " << order_setting(order) << " mask " << mask
                               << " channel " << i;
        }
      }
    }
  }
  // The bound is the quantisation's, not slack: random twists come close to it.
  if (!mecanum::testing::kSanitized) {
    EXPECT_GT(worst, 1.0);
  }
}

namespace {

/// A random line over the legacy line's alphabet and its near misses (exponents, spaces,
/// checksums, signs, letters, other commands' first characters).
std::string random_line(std::mt19937_64& rng) {
  static const std::string kAlphabet =
      "0123456789012345678901234567890123456789::::...--+eE ?*xVS$\t";
  std::uniform_int_distribution<int> kind(0, 3), len(0, 24), pick(0, int(kAlphabet.size()) - 1);
  std::uniform_int_distribution<int> speed(-20, 280), digits(0, 5);
  std::uniform_real_distribution<double> value(-130, 130);
  std::string line;
  if (kind(rng) != 0) {  // mostly well-formed numbers, near and beyond the ranges
    line = std::to_string(speed(rng)) + ":" +
           std::to_string(value(rng)).substr(0, 3 + digits(rng)) + ":" +
           std::to_string(value(rng)).substr(0, 2 + digits(rng));
    std::uniform_int_distribution<std::size_t> at(0, line.size());
    for (int m = kind(rng) - 1; m > 0; --m)  // then a mutation or two
      line.insert(at(rng), 1, kAlphabet[static_cast<std::size_t>(pick(rng))]);
  } else {
    for (int i = len(rng); i > 0; --i) line += kAlphabet[static_cast<std::size_t>(pick(rng))];
  }
  return line;
}

}  // namespace

TEST(VehicleTruth, HostAndFirmwareAgreeOnFuzzedLegacyLines) {
  std::mt19937_64 rng(7);
  const auto cfg = MecanumConfig::nexus_vendor();
  mecanum_fw::Settings factory;
  mecanum_fw::settings_defaults(factory);
  const double q = q_per_mmps(factory), l = factory.half_base + factory.half_span;
  int accepted = 0, rejected = 0;
  const int lines = mecanum::testing::sweep(100000);
  for (int n = 0; n < lines; ++n) {
    const std::string line = random_line(rng);
    if (line.find_first_of("?!") != std::string::npos) continue;  // real-time bytes act at once
    fwtest::Bench bench;                                          // a fresh vehicle, at rest
    bench.send(line + "\n");
    bench.now += 50;  // the link goes quiet: the held line takes effect
    bench.flush();
    const std::string reply = bench.out.take();
    const auto host = parse_legacy_line(line);
    const bool fw_ok = reply == "ok\r\n";
    const bool fw_error = reply.rfind("error:", 0) == 0;
    ASSERT_TRUE(fw_ok || fw_error || reply.empty()) << "'" << line << "' -> '" << reply << "'";
    // A line the firmware answers with ok may be another command (V, S, $...): only a legacy
    // line is the host's to accept, and every one the host accepts must be acknowledged.
    if (host) {
      ASSERT_TRUE(fw_ok) << "host accepts '" << line << "', firmware answers '" << reply << "'";
      ++accepted;
      // The twist the firmware commands (saturated, in its fixed-point unit) is the host's
      // decoded twist saturated by the host's kinematics, within half a unit per component.
      const Twist2 want = saturate(cfg, decode_legacy(LegacyConvention::vendor(), *host));
      const auto got = bench.core.commanded();
      ASSERT_NEAR(got.vx, want.vx, 0.5 / q + 1e-3) << line;
      ASSERT_NEAR(got.vy, want.vy, 0.5 / q + 1e-3) << line;
      ASSERT_NEAR(got.omega, want.omega, 0.5 / (q * l) + 1e-5) << line;
    } else if (line.find_first_not_of("0123456789:.-+ \t") == std::string::npos && !line.empty() &&
               line.find_first_not_of(" \t") != std::string::npos) {
      // Only legacy characters: the firmware reads it as a legacy line and must refuse it too.
      ASSERT_TRUE(fw_error) << "host refuses '" << line << "' (" << host.error()
                            << "), firmware answers '" << reply << "'";
      ++rejected;
    }
  }
  // Both outcomes are exercised, not just one.
  EXPECT_GT(accepted, lines / 20);
  EXPECT_GT(rejected, lines / 20);
}
