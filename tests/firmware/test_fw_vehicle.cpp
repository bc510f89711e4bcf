#include <gtest/gtest.h>

#include <cmath>

#include "fw_harness.hpp"
#include "mecanum_kinematics.h"

using namespace mecanum_fw;
using fwtest::Bench;

TEST(FwWheelPi, StepResponseAndAntiWindup) {
  // Gains as the core derives them from the defaults: q = 25.03 Q8 counts/tick per mm/s.
  Settings st;
  settings_defaults(st);
  const double q = st.counts_per_rev / (3.14159265 * st.wheel_diameter) * 0.01 * 256;
  const int32_t gp = static_cast<int32_t>(std::lround(st.kp / q * 65536));
  const int32_t gi = static_cast<int32_t>(std::lround(st.ki * 0.01 / q * 65536));
  WheelPi pi;
  pi.configure(gp, gi, 255);
  const int32_t e100 = static_cast<int32_t>(std::lround(100 * q));  // 100 mm/s error
  // Step: kp * e plus one tick of integral, in PWM (0.1363 * 100 + 6.82 * 100 * 0.01 = 20.45).
  EXPECT_NEAR(pi.update(e100, 0), 20.45, 0.6);
  const int16_t second = pi.update(e100, 0);
  EXPECT_NEAR(second, 20.45 + 6.82, 0.6);
  // Blocked wheel for 5 s: the output saturates and the integral stops growing.
  for (int i = 0; i < 500; ++i) pi.update(4 * e100, 0);
  EXPECT_EQ(pi.update(4 * e100, 0), 255);
  EXPECT_LE(pi.integral(), 255L << 16);
  // Released and at speed: the output falls back at once (no wound-up integral to unload).
  const int16_t after = pi.update(4 * e100, 4 * e100);
  EXPECT_LE(after, 255);
  EXPECT_LT(pi.update(4 * e100, 5 * e100), after);
  // Asked to rest and at rest: exactly zero, integral cleared.
  EXPECT_EQ(pi.update(0, 0), 0);
  EXPECT_EQ(pi.integral(), 0);
  // Symmetric for reverse motion.
  pi.reset();
  EXPECT_NEAR(pi.update(-e100, 0), -20.45, 0.6);
}

TEST(FwVehicle, LegacyLineDrivesForwardAndThePiLoopSettles) {
  Bench b;
  b.send("200:1.5708:0.0000\n");
  EXPECT_EQ(b.out.take(), "ok\r\n");
  for (int k = 0; k < 30; ++k) {  // keep the link alive like the host does
    b.run(0.1);
    b.send("200:1.5708:0.0000\n");
  }
  EXPECT_EQ(b.core.state(), State::kRun);
  // Vendor wiring: channels 1, 2 forward (+), channels 3, 4 mirrored (-), all near 200 mm/s.
  const float* w = b.core.wheel_speed();
  for (int i = 0; i < 4; ++i)
    EXPECT_NEAR(std::abs(w[i]), 200.0f, 15.0f) << i;  // 1 count = 10 mm/s per tick
  EXPECT_GT(b.pwm[0], 0);
  EXPECT_GT(b.pwm[1], 0);
  EXPECT_LT(b.pwm[2], 0);
  EXPECT_LT(b.pwm[3], 0);
  // Odometry: about 3 s at 200 mm/s after the ramp, straight ahead.
  EXPECT_NEAR(b.core.odom_x(), 200.0f * 3.0f, 60.0f);
  EXPECT_NEAR(b.core.odom_y(), 0.0f, 10.0f);
}

TEST(FwVehicle, RampsLimitTheCommandedAcceleration) {
  Bench b;
  b.send("V 400 0 0\n");
  b.tick();
  // First tick: at most accel * dt = 800 * 0.01 = 8 mm/s (+ one Q8 unit, 0.04 mm/s).
  EXPECT_NEAR(b.core.ramped().vx, 8.0f, 0.05f);
  EXPECT_NEAR(b.core.ramped().vy, 0.0f, 0.05f);
  b.run(0.2);
  EXPECT_NEAR(b.core.ramped().vx, 8.0f * 21, 1.0f);
  for (int k = 0; k < 4; ++k) {  // keep the link alive
    b.send("V 400 0 0\n");
    b.run(0.25);
  }
  EXPECT_NEAR(b.core.ramped().vx, 400.0f, 0.05f);  // arrives exactly at the target
}

TEST(FwVehicle, WatchdogStopsWithinTimeoutPlus300ms) {
  Bench b;
  b.send("V 600 0 0\n");  // the worst case: full speed
  b.run(0.45);
  ASSERT_FALSE(b.all_pwm_zero());
  int ticks_to_zero = 0;
  for (int k = 0; k < 200 && !b.all_pwm_zero(); ++k, ++ticks_to_zero) b.tick();
  // Last command at t = 0; all PWM 0 no later than 500 + 300 ms.
  EXPECT_TRUE(b.all_pwm_zero());
  EXPECT_LE(b.now, 800u);
  EXPECT_EQ(b.core.state(), State::kTimeout);
  EXPECT_NE(b.out.text.find("[MSG:link timeout, stopping]"), std::string::npos);
  b.run(1.0);
  EXPECT_TRUE(b.all_pwm_zero());  // stays stopped: no automatic restart
  b.out.take();
  b.send("V 100 0 0\n");  // a new command resumes
  EXPECT_EQ(b.out.take(), "ok\r\n");
  b.run(0.1);
  EXPECT_EQ(b.core.state(), State::kRun);
  EXPECT_FALSE(b.all_pwm_zero());
}

TEST(FwVehicle, EStopLatchesUntilUnlock) {
  Bench b;
  b.send("V 200 0 0\n");
  b.run(0.3);
  b.out.take();
  b.send("V 20");  // '!' in the middle of a line acts at once
  b.rx('!');
  EXPECT_EQ(b.out.take(), "ALARM:1\r\n");
  b.tick();
  EXPECT_TRUE(b.all_pwm_zero());
  b.send("0 0 0\n");  // the rest of the interrupted line is refused
  EXPECT_EQ(b.out.take(), "error:6\r\n");
  b.send("200:1.5708:0\n");
  EXPECT_EQ(b.out.take(), "error:6\r\n");
  b.run(1.0);
  EXPECT_TRUE(b.all_pwm_zero());
  EXPECT_EQ(b.core.state(), State::kAlarm);
  b.send("$X\n");
  EXPECT_EQ(b.out.take(), "ok\r\n");
  EXPECT_EQ(b.core.state(), State::kIdle);
  b.run(0.5);
  EXPECT_TRUE(b.all_pwm_zero());  // unlocking alone does not move
  b.send("V 100 0 0\n");
  EXPECT_EQ(b.out.take(), "ok\r\n");
}

TEST(FwVehicle, ByteByByteDeliveryWithTicksBetween) {
  Bench b;
  const std::string line = "V 150 -50 0.2\n";
  for (char c : line) {
    b.rx(c);
    b.tick();
  }
  EXPECT_EQ(b.out.take(), "ok\r\n");
  EXPECT_NEAR(b.core.commanded().vx, 150, 0.05);
  EXPECT_NEAR(b.core.commanded().vy, -50, 0.05);
  EXPECT_NEAR(b.core.commanded().omega, 0.2f, 1e-3);
}

TEST(FwVehicle, BadLinesNeverChangeTheMotion) {
  Bench b;
  b.send("V 100 20 0\n");
  b.out.take();
  const BodyTwist before = b.core.commanded();
  const char* bad[] = {"V 100 20\n", "256:0:0\n", "hello\n", "V 1 2 3*00\n", "$77=1\n", "$4=-5\n"};
  const char* replies[] = {"error:2\r\n", "error:3\r\n", "error:1\r\n",
                           "error:5\r\n", "error:7\r\n", "error:8\r\n"};
  for (int i = 0; i < 6; ++i) {
    b.send(bad[i]);
    EXPECT_EQ(b.out.take(), replies[i]) << bad[i];
  }
  b.send(std::string(80, '1') + "\n");  // over-long
  EXPECT_EQ(b.out.take(), "error:4\r\n");
  b.send(std::string("V 5\x01\xff 0 0\n"));  // radio noise
  EXPECT_EQ(b.out.take(), "error:9\r\n");
  EXPECT_EQ(b.core.commanded().vx, before.vx);
  EXPECT_EQ(b.core.commanded().vy, before.vy);
  b.send("V 1 2 3\n");  // and the parser is back in sync
  EXPECT_EQ(b.out.take(), "ok\r\n");
}

TEST(FwVehicle, SettingsListSetAndUse) {
  Bench b;
  b.send("$$\n");
  const std::string list = b.out.take();
  EXPECT_NE(list.find("$0=0.1363\r\n"), std::string::npos) << list;
  EXPECT_NE(list.find("$10=500\r\n"), std::string::npos) << list;
  EXPECT_EQ(list.substr(list.size() - 4), "ok\r\n");
  b.send("$10=200\n");
  EXPECT_EQ(b.out.take(), "ok\r\n");
  EXPECT_TRUE(b.core.take_settings_changed());
  b.send("V 100 0 0\n");
  b.run(0.25);  // timeout now 200 ms
  EXPECT_EQ(b.core.state(), State::kTimeout);
  b.out.take();
  b.send("$13=1123\n");  // channel order naming a wheel twice
  EXPECT_EQ(b.out.take().substr(0, 7), "error:8");
  b.send("$I\n");
  EXPECT_EQ(b.out.take(), "[VER:mecanum-fw 0.2.0]\r\nok\r\n");
  b.send("$RST\n");
  EXPECT_EQ(b.out.take(), "ok\r\n");
  EXPECT_FLOAT_EQ(b.core.settings().timeout_ms, 500);
}

TEST(FwVehicle, StalledWheelReadsZeroAndStatusReport) {
  Bench b;
  b.blocked[0] = true;
  b.send("V 200 0 0\n");
  b.run(0.5);
  EXPECT_EQ(b.core.wheel_speed()[0], 0.0f);  // unlike the vendor's last-edge timing
  b.out.take();
  b.rx('?');
  const std::string s = b.out.take();
  EXPECT_EQ(s.rfind("<Run|V:", 0), 0u) << s;
  EXPECT_NE(s.find("|W:0.0,"), std::string::npos) << s;
  EXPECT_NE(s.find("|C:0,"), std::string::npos) << s;
  EXPECT_NE(s.find("|O:"), std::string::npos) << s;
}

TEST(FwVehicle, TelemetryAtItsPeriod) {
  Bench b;
  b.send("$11=100\n");
  b.out.take();
  b.run(1.0);
  std::size_t n = 0;
  for (std::size_t p = b.out.text.find("<Idle"); p != std::string::npos;
       p = b.out.text.find("<Idle", p + 1))
    ++n;
  EXPECT_EQ(n, 10u);
}

TEST(FwSettings, DefaultsAreTheVendorWiringAndCrcDetectsChanges) {
  Settings s;
  settings_defaults(s);
  uint8_t wheel[4];
  int8_t sign[4];
  ASSERT_TRUE(settings_channels(s, wheel, sign));
  EXPECT_EQ(wheel[0], kFrontLeft);
  EXPECT_EQ(wheel[1], kRearLeft);
  EXPECT_EQ(wheel[2], kRearRight);
  EXPECT_EQ(wheel[3], kFrontRight);
  EXPECT_EQ(sign[0], 1);
  EXPECT_EQ(sign[2], -1);
  EXPECT_EQ(sign[3], -1);
  const uint16_t c1 = crc16(reinterpret_cast<const uint8_t*>(&s), sizeof s);
  s.kp += 0.001f;
  EXPECT_NE(crc16(reinterpret_cast<const uint8_t*>(&s), sizeof s), c1);
  EXPECT_EQ(crc16(reinterpret_cast<const uint8_t*>("123456789"), 9),
            0x29B1);  // CCITT-FALSE check value
}
