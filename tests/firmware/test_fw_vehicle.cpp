#include <gtest/gtest.h>

#include <algorithm>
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
  EXPECT_EQ(b.out.take(), "[VER:mecanum-fw 0.3.0]\r\nok\r\n");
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

// --- Real-time discipline (the same logic the simavr tests check on the ELF) ---

namespace {

/// A sink with the AVR's behaviour: a fixed transmit buffer drained at the
/// link rate by drain(); writing past its room is a test failure (the core
/// must check room() first).
struct TxSink : mecanum_fw::Sink {
  std::string sent, buffer;
  std::size_t capacity = 255;
  bool overflowed = false;
  void write(const char* s) override {
    buffer += s;
    if (buffer.size() > capacity) overflowed = true;
  }
  uint16_t room() const override {
    return static_cast<uint16_t>(buffer.size() >= capacity ? 0 : capacity - buffer.size());
  }
  void drain(std::size_t n) {
    n = std::min(n, buffer.size());
    sent += buffer.substr(0, n);
    buffer.erase(0, n);
  }
};

int occurrences(const std::string& s, const std::string& what) {
  int n = 0;
  for (auto p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST(FwRealtime, BacklogExecutesOnlyTheNewestLineButAcknowledgesEvery) {
  Bench b;
  std::string backlog;
  for (int k = 0; k < 29; ++k) backlog += "V 0 " + std::to_string(100 + 10 * k) + " 0\n";
  backlog += "V 250 0 0\n";
  b.send(backlog);  // all at once
  EXPECT_EQ(occurrences(b.out.take(), "ok\r\n"), 30);
  EXPECT_EQ(b.core.commanded().vy, 0.0f);  // nothing applied yet: the link has not paused
  b.tick();                                // 10 ms of quiet
  EXPECT_NEAR(b.core.commanded().vx, 250.0f, 0.05f);
  EXPECT_EQ(b.core.commanded().vy, 0.0f);
  EXPECT_EQ(b.core.superseded(), 29u);
  EXPECT_EQ(b.core.state(), State::kRun);
}

TEST(FwRealtime, MotionTakesEffectAfterTheQuietGapOrTheHoldLimit) {
  // Sweep the gap after a line around kQuietMs: below it the line waits for
  // the next one (superseded), at or above it the line takes effect.
  for (uint32_t gap = 0; gap <= 4; ++gap) {
    Bench b;
    b.send("V 100 0 0\n");
    b.now += gap;
    b.flush();
    const bool applied = b.core.commanded().vx > 0;
    EXPECT_EQ(applied, gap >= kQuietMs) << "gap " << gap;
    b.send("V 0 50 0\n");
    b.now += kQuietMs;
    b.flush();
    EXPECT_NEAR(b.core.commanded().vy, 50.0f, 0.05f);
    EXPECT_EQ(b.core.superseded(), applied ? 0u : 1u);
  }
  // A link that never pauses: the newest line still takes effect after kHoldMaxMs.
  Bench b;
  uint32_t held_for = 0;
  for (int k = 0; k < 400 && b.core.commanded().vx == 0; ++k, ++b.now, ++held_for) {
    b.send("V " + std::to_string(100 + k) + " 0 0\n");  // a line every ms
  }
  EXPECT_EQ(held_for, kHoldMaxMs + 1u);
  EXPECT_NEAR(b.core.commanded().vx, 100.0f + kHoldMaxMs, 0.05f);  // the newest at that time
}

TEST(FwRealtime, EStopDropsAHeldLineAndTheRestOfTheLine) {
  Bench b;
  b.send("V 200 0 0\n");
  b.send("V 20");
  b.rx('!');
  EXPECT_EQ(b.out.take(), "ok\r\nALARM:1\r\n");
  b.run(0.1);
  EXPECT_TRUE(b.all_pwm_zero());
  EXPECT_EQ(b.core.commanded().vx, 0.0f);  // the held line died with the E-stop
  b.send("0 0 0\n");
  EXPECT_EQ(b.out.take(), "error:6\r\n");
}

TEST(FwRealtime, RepliesNeverExceedTheTransmitRoomAndKeepTheirOrder) {
  Bench b;
  TxSink tx;
  tx.capacity = 40;  // tight: a status report does not fit until it drains
  for (int k = 0; k < 6; ++k) {
    for (char c : std::string("V 10 0 0\nhello\n$I\n?")) {
      while (!b.core.accepting()) b.core.poll(b.now, tx), tx.drain(6);  // as the HAL does
      b.core.receive(c, b.now);
    }
    for (int i = 0; i < 30; ++i) {
      b.core.poll(b.now, tx);
      tx.drain(6);
    }
  }
  tx.capacity = 255;  // then a wide buffer: the reports come
  for (int i = 0; i < 200; ++i) {
    ++b.now;
    b.core.poll(b.now, tx);
    tx.drain(6);
  }
  EXPECT_FALSE(tx.overflowed);
  const std::string& s = tx.sent;
  EXPECT_EQ(occurrences(s, "error:1\r\n"), 6);
  EXPECT_EQ(occurrences(s, "[VER:" MECANUM_FW_VERSION "]\r\nok\r\n"), 6);
  EXPECT_EQ(occurrences(s, "ok\r\n"), 12);
  // Replies in line order: ok, error:1, [VER] ok, repeated.
  std::size_t p = 0;
  for (int k = 0; k < 6; ++k) {
    p = s.find("ok\r\nerror:1\r\n[VER:", p);
    ASSERT_NE(p, std::string::npos) << s;
    ++p;
  }
  // Six '?' while no report fitted: coalesced into fewer, each whole.
  const int reports = occurrences(s, "|R:");
  EXPECT_GE(reports, 1);
  EXPECT_LT(reports, 6);
  EXPECT_EQ(occurrences(s, "<"), occurrences(s, ">\r\n"));
}

TEST(FwRealtime, SettingsListIsWrittenOneLinePerPollAsRoomAllows) {
  Bench b;
  TxSink tx;
  tx.capacity = 24;
  for (char c : std::string("$$\nS\n")) b.core.receive(c, b.now);
  int polls = 0;
  while (b.core.poll(b.now, tx) && polls < 200) {
    ++polls;
    tx.drain(24);
  }
  tx.drain(24);
  EXPECT_FALSE(tx.overflowed);
  EXPECT_GE(polls, kSettingCount);
  EXPECT_EQ(occurrences(tx.sent, "\r\n$"), kSettingCount - 1);
  EXPECT_NE(tx.sent.find("$14=12\r\nok\r\nok\r\n"), std::string::npos) << tx.sent;  // $$ then S
  EXPECT_NE(tx.sent.find("$0=0.1363\r\n"), std::string::npos);
  EXPECT_NE(tx.sent.find("$3=3072\r\n"), std::string::npos);  // typed: an integer
}

TEST(FwRealtime, SettingsChangeOnlyAtRest) {
  Bench b;
  b.send("V 200 0 0\n");
  EXPECT_EQ(b.out.take(), "ok\r\n");
  b.send("$4=500\n");  // held motion: not at rest
  EXPECT_EQ(b.out.take(), "error:10\r\n");
  b.run(0.2);
  b.send("$4=500\n$RST\n$77=1\n$4=-5\n$$\n");
  // Invalid settings keep their own errors; $$ is fine while moving.
  const std::string r = b.out.take();
  EXPECT_EQ(r.substr(0, 30), "error:10\r\nerror:10\r\nerror:7\r\ne") << r;
  EXPECT_NE(r.find("$4=600.0000\r\n"), std::string::npos);
  EXPECT_FALSE(b.core.take_settings_changed());
  b.send("S\n");
  b.run(0.05);
  EXPECT_FALSE(b.core.at_rest());  // still ramping down
  b.send("$4=500\n");
  EXPECT_EQ(b.out.take(), "ok\r\nerror:10\r\n");
  b.run(0.3);
  EXPECT_TRUE(b.core.at_rest());
  b.send("$4=500\n");
  EXPECT_EQ(b.out.take(), "ok\r\n");
  EXPECT_TRUE(b.core.take_settings_changed());
  // In Alarm the vehicle is at rest: settings may change.
  b.rx('!');
  b.send("$10=300\n");
  EXPECT_EQ(b.out.take(), "ALARM:1\r\nok\r\n");
}

TEST(FwRealtime, TypedSettingsRejectFractionsOfIntegers) {
  Bench b;
  b.send("$14=3.5\n$12=255.5\n$10=300.0\n$13=0231\n$14=15\n$0=0.25\n");
  EXPECT_EQ(b.out.take(), "error:8\r\nerror:8\r\nok\r\nok\r\nok\r\nok\r\n");
  EXPECT_EQ(b.core.settings().timeout_ms, 300);
  EXPECT_EQ(b.core.settings().channel_signs, 15);
  EXPECT_FLOAT_EQ(b.core.settings().kp, 0.25f);
  b.send("$$\n");
  const std::string list = b.out.take();
  EXPECT_NE(list.find("$10=300\r\n$11=0\r\n$12=255\r\n$13=231\r\n$14=15\r\n"), std::string::npos)
      << list;
}

TEST(FwRealtime, LatchedStartRefusesMotionUntilUnlock) {
  Settings s;
  settings_defaults(s);
  VehicleCore core;
  core.begin(s, 0, true);  // a reset that was not a power-on
  fwtest::StringSink out;
  EXPECT_EQ(core.state(), State::kAlarm);
  for (char c : std::string("V 100 0 0\n$X\nV 100 0 0\n")) core.receive(c, 0);
  while (core.poll(5, out)) {
  }
  EXPECT_EQ(out.take(), "error:6\r\nok\r\nok\r\n");
  EXPECT_EQ(core.state(), State::kRun);
}

TEST(FwRealtime, OverrunIsReportedAndAMarkedLineIsDropped) {
  Bench b;
  b.core.set_rx_overruns(3);
  b.send(std::string("V 10\0 0 0\n", 10));  // the HAL's marker where bytes were lost
  b.rx('?');
  const std::string r = b.out.take();
  EXPECT_NE(r.find("[MSG:receive overrun]\r\n"), std::string::npos) << r;
  EXPECT_NE(r.find("error:9\r\n"), std::string::npos) << r;
  EXPECT_NE(r.find("|R:3|U:-1,-1,-1,-1|UA:65535,65535,65535,65535>\r\n"), std::string::npos) << r;
  b.run(0.1);
  EXPECT_TRUE(b.all_pwm_zero());
  b.core.set_rx_overruns(3);  // no new loss: no new message
  b.run(0.1);
  EXPECT_EQ(b.out.take().find("overrun"), std::string::npos);
}

TEST(FwRealtime, ABacklogWhileDrivingRampsDownUntilTheNewestLineTakesEffect) {
  Bench b;
  for (int k = 0; k < 40; ++k) {
    b.send("V 300 0 0\n");
    b.tick();
  }
  ASSERT_NEAR(b.core.ramped().vx, 300.0f, 0.05f);
  b.send("V 300 0 0\n");  // one line: held, the vehicle runs on
  EXPECT_NEAR(b.core.commanded().vx, 300.0f, 0.05f);
  b.send("V 300 0 0\n");  // a second back to back: a backlog
  EXPECT_EQ(b.core.commanded().vx, 0.0f);
  // 5 ms more of back-to-back lines: decelerating at $9 (2500 mm/s^2 = 25 mm/s per tick).
  for (int ms = 0; ms < 15; ++ms) {
    b.send("V 300 0 0\n");
    ++b.now;
    if (ms % 10 == 9) b.core.tick(b.now, b.counts, b.pwm);
  }
  EXPECT_NEAR(b.core.ramped().vx, 300.0f - 25.0f, 0.5f);
  EXPECT_EQ(b.core.state(), State::kRun);
  b.send("S\n");  // the newest: the host's stop
  b.run(0.2);
  EXPECT_EQ(b.core.state(), State::kIdle);
  EXPECT_TRUE(b.all_pwm_zero());
  EXPECT_EQ(occurrences(b.out.take(), "ok\r\n"), 40 + 2 + 15 + 1);
}
