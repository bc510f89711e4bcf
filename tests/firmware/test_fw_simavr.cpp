// The real firmware ELF in simavr (ATmega328P @ 16 MHz): legacy command to
// PWM, closed PI loop on simulated encoders, watchdog, garbage, throughput,
// and cycle budgets of the encoder ISR and the control tick.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <memory>
#include <random>

#include "avr_sim.hpp"
#include "sim/avr_timer0.hpp"
#include "sim/sonar_pin_bus.hpp"
#include "sonar_protocol.h"

using avrsim::Firmware;

namespace {

constexpr uint16_t TCCR1A = 0x80, TCCR1B = 0x81, TCCR2A = 0xB0, TCCR2B = 0xB1;

/// The ELF under test; MECANUM_FW_ELF=path runs the suite against another
/// build (how docs/benchmarks.md measured the firmware before this change).
const char* elf() {
  const char* e = std::getenv("MECANUM_FW_ELF");
  return e && *e ? e : MECANUM_FIRMWARE_ELF;
}

std::unique_ptr<Firmware> booted() {
  auto f = std::make_unique<Firmware>(elf());
  f->run_ms(30);  // start-up; bytes sent before RXEN would be dropped by simavr
  EXPECT_NE(f->output().find("[VER:mecanum-fw"), std::string::npos) << f->output();
  f->take_output();
  return f;
}

/// Cycles of one call of the function at `symbol`: from its entry to the
/// return address it finds on the stack (interrupts during the call included).
long cycles_of_next_call(Firmware& f, const char* symbol, long wait_cycles = 16000 * 20) {
  const uint32_t entry = f.symbol(symbol);
  if (!f.run_until_pc(entry, wait_cycles)) return -1;
  const uint16_t sp = static_cast<uint16_t>(f.reg(0x5D) | (f.reg(0x5E) << 8));
  const uint32_t ret = static_cast<uint32_t>((f.reg(sp + 1) << 8) | f.reg(sp + 2)) * 2;
  const auto start = f.avr()->cycle;
  if (!f.run_until_pc(ret, 200000)) return -1;
  return static_cast<long>(f.avr()->cycle - start);
}

/// Cycles of the next run of the interrupt at `vector` (its number): from the
/// vector to past its reti, + 4 for the hardware's entry; -1 if none comes.
long cycles_of_next_isr(Firmware& f, uint32_t vector, long wait_cycles = 16000 * 20) {
  if (!f.run_until_pc(vector * 4, wait_cycles)) return -1;
  const auto start = f.avr()->cycle;
  for (int guard = 0; guard < 2000; ++guard) {
    const bool reti = f.word_at(f.avr()->pc) == 0x9518;
    avr_run(f.avr());
    if (reti) return static_cast<long>(f.avr()->cycle - start) + 4;
  }
  return -1;
}

int count(const std::string& s, const std::string& what) {
  int n = 0;
  for (auto p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST(FwSimavr, PwmTimersRunAt31kHzPhaseCorrect) {
  auto f = booted();
  // Timer1 and Timer2: phase-correct 8-bit (WGMx0), non-inverting on both outputs, clk/1:
  // f = 16 MHz / 510 = 31.4 kHz (the vendor's "31.25 kHz" set-up).
  EXPECT_EQ(f->reg(TCCR2A), 0xA1);
  EXPECT_EQ(f->reg(TCCR2B) & 0x07, 0x01);
  EXPECT_EQ(f->reg(TCCR1A), 0xA1);
  EXPECT_EQ(f->reg(TCCR1B) & 0x1F, 0x01);
  int duty[4];
  f->pwm(duty);
  for (int d : duty) EXPECT_EQ(d, 0);  // at rest after reset
  // The hardware watchdog is armed (WDE) with the 250 ms period (WDP2) against a hung loop.
  const uint8_t wdtcsr = f->reg(0x60);
  EXPECT_TRUE(wdtcsr & 0x08) << int(wdtcsr);
  EXPECT_EQ(wdtcsr & 0x27, 0x04) << int(wdtcsr);
}

TEST(FwSimavr, LegacyLineDrivesAllFourMotorsForwardAndThePiLoopSettles) {
  auto f = booted();
  f->motors = true;
  for (int k = 0; k < 20; ++k) {  // the thesis' host resends every tick (100 ms here)
    f->send("200:1.5708:0.0000\n");
    f->run_ms(100);
  }
  EXPECT_GE(count(f->output(), "ok"), 19);
  int duty[4];
  f->pwm(duty);
  // Vendor wiring: motors 1, 2 forward, 3, 4 mirrored: DIR 2 and 12 high, 8 and 7 low.
  EXPECT_GT(duty[0], 0);
  EXPECT_GT(duty[1], 0);
  EXPECT_LT(duty[2], 0);
  EXPECT_LT(duty[3], 0);
  for (int i = 0; i < 4; ++i)
    EXPECT_NEAR(std::abs(f->wheel_speed[i]), 200.0, 12.0) << "wheel " << i;
  // The firmware's own measurement agrees (status report W: field).
  f->take_output();
  f->send("?");
  f->run_ms(30);
  const std::string status = f->take_output();
  EXPECT_EQ(status.rfind("<Run|", 0), 0u) << status;
  float w[4];
  const auto p = status.find("|W:");
  ASSERT_NE(p, std::string::npos) << status;
  ASSERT_EQ(std::sscanf(status.c_str() + p, "|W:%f,%f,%f,%f", &w[0], &w[1], &w[2], &w[3]), 4)
      << status;
  for (float v : w) EXPECT_NEAR(std::abs(v), 200.0f, 25.0f) << status;
}

TEST(FwSimavr, SilenceStopsEveryMotorWithinTimeoutPlus300ms) {
  auto f = booted();
  f->motors = true;
  f->send("V 400 0 0\n");
  const double sent = f->time_ms();
  f->run_ms(400);
  int duty[4];
  f->pwm(duty);
  EXPECT_NE(duty[0], 0);
  double stopped_at = -1;
  for (int k = 0; k < 100 && stopped_at < 0; ++k) {
    f->run_ms(10);
    f->pwm(duty);
    if (duty[0] == 0 && duty[1] == 0 && duty[2] == 0 && duty[3] == 0) stopped_at = f->time_ms();
  }
  ASSERT_GT(stopped_at, 0) << "PWM never reached 0";
  // The command arrives over the UART a few ms after `sent`; 500 ms timeout + 300 ms.
  EXPECT_LE(stopped_at - sent, 810.0);
  EXPECT_NE(f->output().find("[MSG:link timeout, stopping]"), std::string::npos);
  f->run_ms(500);
  f->pwm(duty);
  for (int d : duty) EXPECT_EQ(d, 0);
}

TEST(FwSimavr, GarbageGetsErrorsAndNoMotion) {
  auto f = booted();
  f->send("hello\n256:0:0\nV 1 2\n\x01\x02\xff\n200:abc:0\n");
  f->run_ms(100);
  const std::string out = f->take_output();
  EXPECT_EQ(count(out, "error:"), 5) << out;
  EXPECT_EQ(count(out, "ok"), 0) << out;
  int duty[4];
  f->pwm(duty);
  for (int d : duty) EXPECT_EQ(d, 0);
}

TEST(FwSimavr, NoLostByteAtA21ByteCommandEvery10ms) {
  auto f = booted();
  const std::string cmd = "V 123.45 -56.7 0.123\n";
  ASSERT_EQ(cmd.size(), 20u + 1u);  // 21 bytes
  for (int k = 0; k < 200; ++k) {
    f->send(cmd);
    f->run_ms(10);
  }
  f->run_ms(50);
  const std::string out = f->take_output();
  EXPECT_EQ(count(out, "ok\r\n"), 200) << out.substr(0, 200);
  EXPECT_EQ(count(out, "error"), 0);
}

TEST(FwSimavr, CycleBudgetsOfEncoderIsrAndControlTick) {
  auto f = booted();
  // Encoder ISR (PCINT1, three encoders on port C): from the vector to past its reti.
  long isr_cycles = -1;
  for (int attempt = 0; attempt < 3 && isr_cycles < 0; ++attempt) {
    f->set_pin('C', 0, attempt % 2 == 0 ? 1 : 0);
    isr_cycles = cycles_of_next_isr(*f, 4, 2000);  // PCINT1 is vector 4
  }
  ASSERT_GT(isr_cycles, 0) << "ISR not observed";
  RecordProperty("encoder_isr_cycles", static_cast<int>(isr_cycles));
  std::printf("encoder ISR (PCINT1, 3 encoders): %ld cycles\n", isr_cycles);
  EXPECT_LE(isr_cycles, 80);

  // One control tick while driving: VehicleCore::tick from entry to return.
  f->motors = true;
  f->send("V 300 100 0.5\n");
  f->run_ms(200);
  long worst = 0;
  for (int n = 0; n < 5; ++n) {
    const long c = cycles_of_next_call(*f, "_ZN10mecanum_fw11VehicleCore7control");
    ASSERT_GT(c, 0) << "control tick not observed";
    worst = std::max(worst, c);
  }
  RecordProperty("control_tick_cycles", static_cast<int>(worst));
  std::printf("control tick (VehicleCore::control, worst of 5, incl. interrupts): %ld cycles\n",
              worst);
  EXPECT_LE(worst, 3000);

  // The whole 10 ms slot's work (control, then float odometry + telemetry
  // check after the PWM is written), for the record.
  const long rest = cycles_of_next_call(*f, "_ZN10mecanum_fw11VehicleCore9tick_rest");
  ASSERT_GT(rest, 0);
  const long all = worst + rest;
  RecordProperty("whole_tick_cycles", static_cast<int>(all));
  std::printf(
      "whole tick (control + odometry + telemetry check): %ld cycles = %.2f ms of the 10 ms slot\n",
      all, all / 16000.0);
  EXPECT_LT(all, 16000 * 5);  // well inside the 10 ms slot
}

TEST(FwSimavr, SettingsPersistInEepromAndInvalidEepromLoadsDefaults) {
  Firmware f(elf());
  f.run_ms(30);
  EXPECT_NE(f.output().find("[MSG:defaults loaded]"), std::string::npos)
      << f.output();  // blank EEPROM
  f.take_output();
  f.send("$10=300\n");
  f.run_ms(300);  // EEPROM writes take ~3.4 ms per changed byte
  EXPECT_NE(f.take_output().find("ok"), std::string::npos);
  f.power_cycle();
  f.run_ms(30);
  EXPECT_EQ(f.output().find("defaults loaded"), std::string::npos) << f.output();
  f.take_output();
  f.send("$$\n");
  f.run_ms(100);
  EXPECT_NE(f.take_output().find("$10=300\r\n"), std::string::npos);
  // Corrupt one stored byte: the CRC no longer matches, so the defaults come back.
  uint8_t byte = 0;
  avr_eeprom_desc_t d{&byte, 6, 1};
  avr_ioctl(f.avr(), AVR_IOCTL_EEPROM_GET, &d);
  byte ^= 0x5A;
  avr_ioctl(f.avr(), AVR_IOCTL_EEPROM_SET, &d);
  f.power_cycle();
  f.run_ms(30);
  EXPECT_NE(f.output().find("[MSG:defaults loaded]"), std::string::npos) << f.output();
  f.take_output();
  f.send("$$\n");
  f.run_ms(100);
  EXPECT_NE(f.take_output().find("$10=500\r\n"), std::string::npos);
}

// D13 was the heartbeat LED; with the sonar bus it is the RS485 transceiver's
// direction (docs/hardware.md): an output, driving only while a frame goes out
// (a trigger or getDist frame every ~36 ms, 2.6 ms each at 19200 baud).
TEST(FwSimavr, D13DrivesTheSonarTransceiverOnlyWhileAFrameGoesOut) {
  auto f = booted();
  ASSERT_TRUE(f->reg(0x24) & (1 << 5)) << "DDRB5: D13 not an output";
  int high = 0, rises = 0, samples = 0;
  bool last = f->reg(0x25) & (1 << 5);
  for (; samples < 20000; ++samples) {  // 2 s in 0.1 ms steps
    f->run_ms(0.1);
    const bool now = f->reg(0x25) & (1 << 5);
    high += now;
    rises += now && !last;
    last = now;
  }
  // No sensor answers here: every frame is a ping or a getDist of the round
  // robin (dead sensors are re-probed every 2 s), so the bus is driven a few
  // percent of the time and never held.
  EXPECT_GE(rises, 5);
  EXPECT_GT(high, 0);
  EXPECT_LT(high, samples / 5);
  EXPECT_FALSE(last && high == samples);
}

// ---------------------------------------------------------------------------
// Real-time discipline (issue "Hardening", part 1). Times are simulated ms on
// the real ELF; bytes paced at the wire's rate arrive when they are fed.

namespace {

bool all_zero(const Firmware& f) {
  int d[4];
  f.pwm(d);
  return d[0] == 0 && d[1] == 0 && d[2] == 0 && d[3] == 0;
}

/// Runs until byte `index` (counted since clear_fed) was put on the wire; its time in ms, or -1.
double run_until_fed(Firmware& f, std::size_t index, double limit_ms) {
  const double end = f.time_ms() + limit_ms;
  while (f.fed().size() <= index) {
    if (f.time_ms() > end) return -1;
    f.run_ms(0.02);
  }
  return static_cast<double>(f.fed()[index]) / Firmware::kHz * 1e3;
}

/// Runs until every PWM output reads 0; the time in ms, or -1 after limit_ms.
double run_until_stopped(Firmware& f, double limit_ms) {
  const double end = f.time_ms() + limit_ms;
  while (!all_zero(f)) {
    if (f.time_ms() > end) return -1;
    f.run_ms(0.02);
  }
  return f.time_ms();
}

/// The host's loop: `line` every 10 ms for `ms`.
void drive(Firmware& f, const std::string& line, int ms) {
  for (int t = 0; t < ms; t += 10) {
    f.send(line);
    f.run_ms(10);
  }
}

/// Longest interval between two control updates (entries of motors::set), ms.
double longest_control_period(const Firmware& f) {
  double worst = 0;
  for (std::size_t i = 1; i < f.probe_hits.size(); ++i)
    worst = std::max(worst, static_cast<double>(f.probe_hits[i] - f.probe_hits[i - 1]) / 16e3);
  return worst;
}

std::string garbage(std::mt19937& rng, int n) {
  std::string g;
  std::uniform_int_distribution<int> byte(0, 255);
  while (static_cast<int>(g.size()) < n) {
    const char c = static_cast<char>(byte(rng));
    if (c != '!' && c != '?') g += c;  // the real-time characters are the test's own
  }
  return g;
}

}  // namespace

TEST(FwSimavr, EStopDuringAGarbageFloodZeroesEveryPwmWithin2ms) {
  std::mt19937 rng(7);
  double worst = 0;
  // Flood lengths around the 64-byte receive buffer; '!' at several offsets
  // inside a line that follows the flood (70: a line already too long).
  // Two floods: random bytes (few newlines: long lines being dropped), and
  // "x\n" (an error:1 reply per 2 bytes: the transmit side saturates, the
  // reply queue fills, the 64-byte receive buffer fills and overruns).
  for (int flood : {0, 40, 63, 64, 65, 200, 500, -200, -500}) {
    auto f = booted();
    f->motors = true;
    f->pace_us = Firmware::kByteUs * 1.01;  // the link at full rate
    for (int offset : {0, 1, 9, 40, 70}) {
      SCOPED_TRACE("flood " + std::to_string(flood) + " offset " + std::to_string(offset));
      f->send("\n$X\n");
      drive(*f, "V 300 0 0\n", 150);
      ASSERT_FALSE(all_zero(*f));
      std::string line = "V 300 0 0 ";
      line.resize(static_cast<std::size_t>(offset), '0');
      std::string junk = flood >= 0 ? garbage(rng, flood) : std::string();
      while (static_cast<int>(junk.size()) < -flood) junk += "x\n";
      const std::string before = junk + line;
      f->clear_fed();
      f->send(before + "!");
      const double bang = run_until_fed(*f, before.size(), 2000);
      ASSERT_GT(bang, 0);
      const double off = run_until_stopped(*f, 100);
      ASSERT_GT(off, 0) << "PWM still running 100 ms after '!'";
      worst = std::max(worst, off - bang);
      EXPECT_LE(off - bang, 2.0);
      // It stays off (latched) while the replies to the flood drain (up to
      // 250 x error:1 behind a 57600 baud link) ...
      f->send("\n");
      std::string out;
      for (int k = 0, quiet = 0; k < 3000 && quiet < 30; ++k) {
        f->run_ms(1);
        const std::string o = f->take_output();
        quiet = o.empty() ? quiet + 1 : 0;
        out += o;
        ASSERT_TRUE(all_zero(*f));
      }
      // ... and refuses motion. (The first "\n" may have been lost to the
      // overrun; then the marker drops the next line: send one more.)
      f->send("\nV 300 0 0\n?");
      for (int k = 0; k < 100; ++k) {
        f->run_ms(1);
        out += f->take_output();
        ASSERT_TRUE(all_zero(*f));
      }
      EXPECT_NE(out.find("ALARM:1"), std::string::npos) << out;
      EXPECT_NE(out.find("error:6"), std::string::npos) << out;
      EXPECT_NE(out.find("<Alarm|"), std::string::npos) << out;
      if (flood == -500) {
        EXPECT_NE(out.find("[MSG:receive overrun]"), std::string::npos) << out;
      }
    }
  }
  RecordProperty("estop_flood_worst_us", static_cast<int>(worst * 1000));
  std::printf("E-stop after a garbage flood: PWM 0 at most %.3f ms after '!'\n", worst);
}

TEST(FwSimavr, EStopAfterTenStatusRequestsWithin1ms) {
  auto f = booted();
  f->motors = true;
  f->pace_us = Firmware::kByteUs * 1.01;
  drive(*f, "V 300 0 0\n", 200);
  ASSERT_FALSE(all_zero(*f));
  for (int n : {3, 10}) {
    f->send("\n$X\n");
    drive(*f, "V 300 0 0\n", 100);
    ASSERT_FALSE(all_zero(*f));
    f->take_output();
    f->clear_fed();
    f->send(std::string(static_cast<std::size_t>(n), '?') + "!");
    const double bang = run_until_fed(*f, static_cast<std::size_t>(n), 100);
    const double off = run_until_stopped(*f, 1000);
    ASSERT_GT(off, 0);
    std::printf("'!' after %d x '?': PWM 0 after %.3f ms\n", n, off - bang);
    RecordProperty("estop_after_status_" + std::to_string(n) + "_us",
                   static_cast<int>((off - bang) * 1000));
    EXPECT_LE(off - bang, 1.0);
    f->run_ms(100);
    const std::string out = f->take_output();
    EXPECT_GE(count(out, "|R:"), 1) << out;  // the reports still come (coalesced)
    EXPECT_EQ(count(out, "ALARM:1"), 1) << out;
  }
}

TEST(FwSimavr, DriveLinesInterleavedWithStatusAtFullLinkRateThenEStop) {
  auto f = booted();
  f->motors = true;
  f->pace_us = Firmware::kByteUs * 1.01;
  drive(*f, "V 400 0 0\n", 600);
  f->take_output();
  // Back to back, the lines are a backlog: the vehicle ramps down from
  // 400 mm/s at 2500 mm/s^2 meanwhile, and still moves when '!' comes.
  std::string burst;
  for (int k = 0; k < 40; ++k) burst += "V 400 0 0\n?";
  f->clear_fed();
  f->send(burst + "!");
  const double bang = run_until_fed(*f, burst.size(), 1000);
  ASSERT_GT(bang, 0);
  ASSERT_FALSE(all_zero(*f));  // driving when '!' arrives
  const double off = run_until_stopped(*f, 1000);
  ASSERT_GT(off, 0);
  std::printf("'!' after 40 x \"V 400 0 0\\n?\" at the link rate: PWM 0 after %.3f ms\n",
              off - bang);
  EXPECT_LE(off - bang, 2.0);
  f->run_ms(300);
  EXPECT_TRUE(all_zero(*f));
  f->send("?");
  f->run_ms(30);
  const std::string out = f->take_output();
  EXPECT_EQ(count(out, "ok\r\n"), 40) << out;
  EXPECT_NE(out.find("|R:0|U:"), std::string::npos) << out;  // nothing was lost
}

TEST(FwSimavr, SettingsListAndStatusNeverStretchTheControlPeriod) {
  auto f = booted();
  f->motors = true;
  drive(*f, "V 300 100 0.5\n", 200);
  f->probe_pc = f->symbol("_ZN6motors3set");
  f->probe_hits.clear();
  f->take_output();
  for (int k = 0; k < 40; ++k) {
    std::string s = "V 300 100 0.5\n";
    if (k == 2 || k == 20) s += "$$\n";
    if (k == 6) s += "?????";
    if (k == 10) s += "$4=500\n";  // refused while moving (error:10), costs nothing
    if (k == 14) s += "$I\n";
    f->send(s);
    f->run_ms(10);
  }
  const double worst = longest_control_period(*f);
  std::printf("longest control period with $$, 5 x ?, $4= and $I while driving: %.2f ms\n", worst);
  RecordProperty("control_period_worst_us", static_cast<int>(worst * 1000));
  EXPECT_GE(f->probe_hits.size(), 38u);
  EXPECT_LE(worst, 11.0);
  const std::string out = f->take_output();
  EXPECT_EQ(count(out, "$14=12\r\n"), 2) << out;
  EXPECT_EQ(count(out, "error:10"), 1) << out;
  EXPECT_NE(out.find("[VER:"), std::string::npos);
}

TEST(FwSimavr, EepromWritesWithRealTimingNeverStretchTheControlPeriod) {
  Firmware f(elf());
  f.eeprom_write_us = 3400;  // the ATmega328P's EEPROM programming time
  f.motors = true;
  f.probe_pc = f.symbol("_ZN6motors3set");
  f.run_ms(400);  // blank EEPROM: the defaults are written back (52 bytes, 177 ms)
  f.probe_hits.clear();
  const int boot_writes = f.eeprom_writes;
  f.send("$0=0.2\n$1=7\n$2=101\n$4=590\n$5=151\n$6=149\n$7=801\n$9=2400\n$10=300\n");
  f.run_ms(150);
  f.send("$RST\n");
  f.run_ms(20);
  drive(f, "V 200 0 0\n", 300);  // driving while the EEPROM is still being written
  const double worst = longest_control_period(f);
  std::printf("longest control period during %d EEPROM writes (3.4 ms each): %.2f ms\n",
              f.eeprom_writes - boot_writes, worst);
  RecordProperty("control_period_eeprom_worst_us", static_cast<int>(worst * 1000));
  EXPECT_GT(boot_writes, 40);
  EXPECT_GT(f.eeprom_writes - boot_writes, 20);
  EXPECT_EQ(f.eeprom_busy_violations, 0);  // never touches the EEPROM while it is busy
  EXPECT_LE(worst, 11.0);
  EXPECT_EQ(count(f.output(), "ok\r\n"), 10 + 30) << f.output();
  // The last write ($RST) completed: the defaults come back from EEPROM after a power cycle.
  f.run_ms(300);
  f.power_cycle();
  f.run_ms(30);
  EXPECT_EQ(f.output().find("defaults loaded", f.output().rfind("[VER:")), std::string::npos);
  f.take_output();
  f.send("$$\n");
  f.run_ms(100);
  EXPECT_NE(f.take_output().find("$10=500\r\n"), std::string::npos);
}

TEST(FwSimavr, StatusEvery10msFor2sNoWatchdogReset) {
  auto f = booted();
  f->motors = true;
  for (int k = 0; k < 200; ++k) {
    f->send(k % 5 == 0 ? "V 150 0 0\n?" : "?");
    f->run_ms(10);
  }
  f->run_ms(100);
  const std::string out = f->take_output();
  EXPECT_EQ(out.find("[VER:"), std::string::npos) << "the MCU was reset";
  const int reports = count(out, "<Run|");
  // The reports keep the link busy: at least 80 % of what 2 s at 57143 baud carry.
  const double report_bytes = static_cast<double>(out.size() - 4 * 40);  // less the oks
  std::printf("'?' every 10 ms for 2 s: %d reports of %.0f bytes, %d resets\n", reports,
              report_bytes / std::max(reports, 1), count(out, "[VER:"));
  EXPECT_GE(report_bytes, 0.8 * 2.0 * 5714.0);
  for (std::size_t p = out.find('<'); p != std::string::npos; p = out.find('<', p + 1)) {
    const std::size_t next = out.find('<', p + 1), end = out.find(">\r\n", p);
    EXPECT_TRUE(end != std::string::npos && end < next) << out.substr(p, 300);
  }
  EXPECT_EQ(count(out, "<"), count(out, ">\r\n"));  // every report whole
  EXPECT_EQ(count(out, "ok\r\n"), 40);
}

TEST(FwSimavr, WatchdogResetAfterEStopBootsLatchedUntilUnlock) {
  auto f = booted();
  f->motors = true;
  drive(*f, "V 300 0 0\n", 200);
  f->send("!");
  f->run_ms(20);
  ASSERT_TRUE(all_zero(*f));
  f->take_output();
  f->disable_watchdog_kick();  // the main loop hangs
  double reset_at = -1;
  for (int k = 0; k < 400 && reset_at < 0; ++k) {
    f->run_ms(1);
    if (f->output().find("[VER:") != std::string::npos) reset_at = k;
  }
  f->restore_watchdog_kick();
  ASSERT_GT(reset_at, 0) << "no watchdog reset";
  f->run_ms(30);
  std::string out = f->take_output();
  EXPECT_NE(out.find("[MSG:reset by watchdog, alarm latched]"), std::string::npos) << out;
  f->send("?");
  f->run_ms(30);
  EXPECT_EQ(f->take_output().rfind("<Alarm|", 0), 0u);
  // Motion is refused until $X, and nothing moves.
  for (int k = 0; k < 20; ++k) {
    f->send("V 300 0 0\n");
    f->run_ms(10);
    EXPECT_TRUE(all_zero(*f));
  }
  EXPECT_EQ(count(f->take_output(), "error:6\r\n"), 20);
  f->send("$X\n");
  f->run_ms(20);
  EXPECT_EQ(f->take_output(), "ok\r\n");
  drive(*f, "V 300 0 0\n", 100);
  EXPECT_FALSE(all_zero(*f));
  // A power-on starts unlatched and says nothing about a reset.
  f->power_cycle();
  f->run_ms(30);
  out = f->take_output();
  EXPECT_EQ(out.find("alarm latched"), std::string::npos) << out;
  f->send("?");
  f->run_ms(30);
  EXPECT_EQ(f->take_output().rfind("<Idle|", 0), 0u);
}

TEST(FwSimavr, BacklogOf30LinesExecutesOnlyTheNewest) {
  auto f = booted();
  f->motors = true;
  // A stalled radio releases 0.3 s of lines at once: 29 sideways, the newest forward.
  std::string backlog;
  for (int k = 0; k < 29; ++k) backlog += "V 0 " + std::to_string(100 + 10 * k) + " 0\n";
  backlog += "V 250 0 0\n";
  f->clear_fed();
  f->send(backlog);
  bool sideways = false;
  while (f->fed().size() < backlog.size() || f->time_ms() < 0) {
    f->run_ms(0.1);
    int d[4];
    f->pwm(d);
    sideways = sideways || d[0] < 0 || d[2] > 0;  // vy > 0: motor 1 backwards, 3 (mirrored) +
  }
  for (int k = 0; k < 3000; ++k) {  // 300 ms more
    f->run_ms(0.1);
    int d[4];
    f->pwm(d);
    sideways = sideways || d[0] < 0 || d[2] > 0;
  }
  EXPECT_FALSE(sideways) << "a superseded line moved the vehicle";
  EXPECT_EQ(count(f->take_output(), "ok\r\n"), 30);  // every line acknowledged
  f->run_ms(100);
  f->send("?");
  f->run_ms(30);
  const std::string status = f->take_output();
  EXPECT_EQ(status.rfind("<Run|V:250.0,0.0,0.000|", 0), 0u) << status;  // the newest line's twist
  int d[4];
  f->pwm(d);
  EXPECT_GT(d[0], 0);
  EXPECT_GT(d[1], 0);
  EXPECT_LT(d[2], 0);
  EXPECT_LT(d[3], 0);
}

TEST(FwSimavr, SettingsChangeWhileMovingIsRefused) {
  auto f = booted();
  f->motors = true;
  drive(*f, "V 200 0 0\n", 200);
  f->take_output();
  f->send("$4=500\n");
  f->run_ms(10);
  EXPECT_EQ(f->take_output(), "error:10\r\n");
  f->send("$RST\n");
  f->run_ms(10);
  EXPECT_EQ(f->take_output(), "error:10\r\n");
  f->send("S\n");
  f->run_ms(300);  // ramped to rest
  ASSERT_TRUE(all_zero(*f));
  f->take_output();
  f->send("$4=500\n");
  f->run_ms(10);
  EXPECT_EQ(f->take_output(), "ok\r\n");
}

namespace {

/// Longest single call of `symbol` during the next `ms` (interrupts included).
long worst_call(Firmware& f, const char* symbol, double ms) {
  const double end = f.time_ms() + ms;
  long worst = 0;
  while (f.time_ms() < end) {
    const long wait = static_cast<long>((end - f.time_ms()) * 16000) + 1;
    const long c = cycles_of_next_call(f, symbol, wait);
    if (c < 0) break;
    worst = std::max(worst, c);
  }
  return worst;
}

/// Cycles of the next run of the interrupt at `vector` (byte address), from
/// the vector to past its reti, + 4 for the hardware's entry.
long next_isr_cycles(Firmware& f, uint32_t vector, long wait_cycles) {
  if (!f.run_until_pc(vector, wait_cycles)) return -1;
  const auto start = f.avr()->cycle;
  for (int guard = 0; guard < 2000; ++guard) {
    const bool reti = f.word_at(f.avr()->pc) == 0x9518;
    avr_run(f.avr());
    if (reti) return static_cast<long>(f.avr()->cycle - start) + 4;
  }
  return -1;
}

}  // namespace

TEST(FwSimavr, WorstCaseTickAndMainLoopJobsAreBudgeted) {
  auto f = booted();
  f->motors = true;
  // The watchdog-timeout tick: one command, then silence across the 500 ms timeout.
  f->send("V 300 100 0.5\n");
  f->run_ms(480);
  const long timeout_control = worst_call(*f, "_ZN10mecanum_fw11VehicleCore7control", 60);
  ASSERT_NE(f->output().find("[MSG:link timeout, stopping]"), std::string::npos);
  // Driving on the legacy command (trigonometry when the line is parsed), with
  // telemetry every tick and status requests: the longest tick and the
  // longest job of each kind between ticks.
  f->run_ms(300);  // ramped to rest: settings may change
  f->send("$11=10\n");
  long control = 0, tick = 0, receive = 0, poll = 0;
  for (int k = 0; k < 6; ++k) {
    f->send("200:1.5708:0.5000\n?");
    control = std::max(control, worst_call(*f, "_ZN10mecanum_fw11VehicleCore7control", 10));
    f->send("200:0.7854:-0.5000\n");
    tick = std::max(tick, worst_call(*f, "_ZN10mecanum_fw11VehicleCore9tick_rest", 10));
    f->send("200:2.3562:0.2500\n?");
    receive = std::max(receive, worst_call(*f, "_ZN10mecanum_fw11VehicleCore7receive", 10));
    f->send("$$\n200:1.5708:0.5000\n?");
    poll = std::max(poll, worst_call(*f, "_ZN10mecanum_fw11VehicleCore4poll", 10));
  }
  EXPECT_GE(count(f->output(), "<Run|"), 3);
  // RX interrupt: an ordinary byte, and '!' (which switches the PWM off in it).
  f->send("V");
  const long rx_isr = next_isr_cycles(*f, 18 * 4, 16000 * 5);
  f->send("!");
  const long estop_isr = next_isr_cycles(*f, 18 * 4, 16000 * 5);
  std::printf(
      "cycles: control %ld (timeout tick %ld), odometry + telemetry %ld, receive %ld, poll %ld, RX "
      "ISR %ld "
      "('!' %ld)\n",
      control, timeout_control, tick, receive, poll, rx_isr, estop_isr);
  RecordProperty("control_cycles", static_cast<int>(control));
  RecordProperty("control_timeout_cycles", static_cast<int>(timeout_control));
  RecordProperty("tick_rest_cycles", static_cast<int>(tick));
  RecordProperty("receive_cycles", static_cast<int>(receive));
  RecordProperty("poll_cycles", static_cast<int>(poll));
  RecordProperty("rx_isr_cycles", static_cast<int>(rx_isr));
  RecordProperty("estop_isr_cycles", static_cast<int>(estop_isr));
  EXPECT_LE(control, 3000);
  EXPECT_LE(timeout_control, 8000);  // the stop ramp's float set-up, once
  // The main loop starts a job only with >= 1 ms (16000 cycles; output: 2 ms)
  // left before the tick, so a job that fits never delays it.
  EXPECT_LE(tick, 16000);
  EXPECT_LE(receive, 14000);  // started with >= 1 ms left
  EXPECT_LE(poll, 28000);     // started with >= 2 ms left
  EXPECT_GT(rx_isr, 0);
  EXPECT_LE(rx_isr, 120);
  EXPECT_GT(estop_isr, 0);
  EXPECT_LE(estop_isr, 120);
}

TEST(FwSimavr, AMotionLineTakesEffectOnlyAfterTheLinkPauses) {
  // Two lines, a sideways one and then a forward one, with a gap between
  // them swept around the 2 ms quiet threshold (1 ms clock: 1..2 ms real).
  for (double gap_ms : {0.0, 0.3, 0.6, 0.9, 20.0, 40.0}) {
    SCOPED_TRACE("gap " + std::to_string(gap_ms) + " ms");
    auto f = booted();
    f->motors = true;
    f->pace_us = Firmware::kByteUs * 1.01;
    const std::string first = "V 0 300 0\n";
    f->clear_fed();
    f->send(first);
    ASSERT_GT(run_until_fed(*f, first.size() - 1, 100), 0);
    bool sideways = false;
    const auto watch = [&](double ms) {
      for (double t = 0; t < ms; t += 0.1) {
        f->run_ms(0.1);
        int d[4];
        f->pwm(d);
        sideways = sideways || d[0] < 0 || d[2] > 0;
      }
    };
    watch(Firmware::kByteUs / 1000 + gap_ms);  // the '\n' arrives, then the gap
    f->send("V 300 0 0\n");
    watch(100);
    if (gap_ms < 1.0)
      EXPECT_FALSE(sideways) << "the first line should have been superseded";
    else
      EXPECT_TRUE(sideways) << "the first line should have been executed";
    int d[4];
    f->pwm(d);
    EXPECT_GT(d[0], 0);  // the newest line drives forward either way
    EXPECT_LT(d[2], 0);
    EXPECT_EQ(count(f->output(), "ok\r\n"), 2);
  }
}

TEST(FwSimavr, BacklogEndingInAStopDoesNotMoveTheVehicle) {
  // The host drove, the radio stalled, the vehicle's watchdog stopped it; the
  // host meanwhile sent 0.3 s of lines and then its stop: all arrive at once.
  auto f = booted();
  f->motors = true;
  drive(*f, "V 300 0 0\n", 300);
  f->run_ms(900);  // timeout, ramped to rest
  ASSERT_TRUE(all_zero(*f));
  f->take_output();
  std::string backlog;
  for (int k = 0; k < 29; ++k) backlog += "V 300 0 0\n";
  backlog += "S\n";
  f->clear_fed();
  f->send(backlog);
  double travel_mm = 0;
  for (int k = 0; k < 10000; ++k) {  // 1 s
    f->run_ms(0.1);
    double v = 0;
    for (double w : f->wheel_speed) v += std::abs(w) / 4;
    travel_mm += v * 1e-4;
  }
  std::printf("backlog of 29 x V 300 + S, vehicle at rest: the wheels travel %.1f mm\n", travel_mm);
  RecordProperty("backlog_travel_um", static_cast<int>(travel_mm * 1000));
  EXPECT_LT(travel_mm, 1.0);
  EXPECT_EQ(count(f->take_output(), "ok\r\n"), 30);
}

TEST(FwSimavr, BacklogAfterAStallStopsSoonerThanTheStaleLinesWouldDrive) {
  // Driving at 300 mm/s, the radio stalls for 0.3 s (less than the 0.5 s
  // command timeout: the vehicle runs on), then releases the host's queued
  // lines at once: 29 x "V 300.00 0.00 0.000" and the host's stop, S.
  auto f = booted();
  f->motors = true;
  drive(*f, "V 300.00 0.00 0.000\n", 500);
  f->run_ms(300);
  ASSERT_FALSE(all_zero(*f));
  f->take_output();
  std::string backlog;
  for (int k = 0; k < 29; ++k) backlog += "V 300.00 0.00 0.000\n";
  backlog += "S\n";
  f->clear_fed();
  f->send(backlog);
  double travel_mm = 0, stopped_at = -1;
  const double start = f->time_ms();
  for (int k = 0; k < 10000; ++k) {  // 1 s
    f->run_ms(0.1);
    double v = 0;
    for (double w : f->wheel_speed) v += std::abs(w) / 4;
    travel_mm += v * 1e-4;
    if (stopped_at < 0 && all_zero(*f)) stopped_at = f->time_ms() - start;
  }
  const double burst_ms = backlog.size() * Firmware::kByteUs / 1000;
  std::printf(
      "backlog of 29 x V 300 + S (%.0f ms on the wire) while driving at 300 mm/s: PWM 0 after "
      "%.0f ms, the wheels travel %.1f mm\n",
      burst_ms, stopped_at, travel_mm);
  RecordProperty("backlog_driving_travel_um", static_cast<int>(travel_mm * 1000));
  // The stop ramp from 300 mm/s at 2500 mm/s^2 (from the second line on):
  // 18 mm, plus the motor model's lag (tau 50 ms: 15 mm). Executing the
  // stale lines instead runs on at 300 mm/s for the whole burst (+34 mm).
  EXPECT_LT(travel_mm, 45.0);
  EXPECT_LT(stopped_at, burst_ms + 50);
  EXPECT_EQ(count(f->take_output(), "ok\r\n"), 30);
}

// ---------------------------------------------------------------------------------------------
// The firmware's sonar bus master and software UART against four sensors emulated bit by bit
// on D6/D13. Found with these tests: the bit clock slipped by half a bit near the end of Timer0's
// period (8-bit arithmetic), and every second received byte was lost (PCINT2 saw no change of D6
// between two start bits); both fixed in firmware/avr/.

namespace {

/// The firmware's bus with the four sensors behind it at the pin level: the AVR runner's own
/// bus emulation (src/sim/sonar_pin_bus: 8N1 decoded from D6 while D13 drives, answers driven
/// bit by bit, the sensors of sim/sonar_bus_model), answering the distances in `cm`, with
/// Timer0 as on the chip (src/sim/avr_timer0.hpp). Records what the sensors hear and
/// samples the stack pointer every 2 us.
struct SonarPins {
  static constexpr avr_cycle_count_t kSample = 32;

  Firmware& f;
  mecanum::sim::Timer0AsOnTheChip timer0{f.avr()};
  mecanum::sim::SonarPinBus bus;
  std::map<uint8_t, uint16_t> cm;                    // sensors that answer, and their distance
  std::vector<std::pair<double, uint8_t>> triggers;  // (ms, address) of every trigger heard
  std::vector<std::pair<double, uint8_t>> asks;      // ... and every getDist
  int min_sp = 0x8FF;                                // RAMEND

  explicit SonarPins(Firmware& fw) : f(fw) {
    bus.set_echo([this](uint8_t address, double) -> std::optional<double> {
      const auto it = cm.find(address);
      if (it == cm.end()) return std::numeric_limits<double>::quiet_NaN();  // silent
      if (it->second == mecanum_fw::kSonarNoEcho) return std::nullopt;
      return it->second * 10.0;
    });
    bus.set_listener([this](const mecanum_fw::SonarFrame& fr, double t) {
      if (fr.command == mecanum_fw::kSonarTrigger) triggers.emplace_back(t * 1e3, fr.address);
      if (fr.command == mecanum_fw::kSonarGetDist) asks.emplace_back(t * 1e3, fr.address);
    });
    f.attach(bus);
    avr_cycle_timer_register(f.avr(), kSample, on_sample, this);
  }
  static avr_cycle_count_t on_sample(avr_t*, avr_cycle_count_t when, void* p) {
    auto* self = static_cast<SonarPins*>(p);
    self->min_sp = std::min<int>(self->min_sp, self->f.reg(0x5D) | (self->f.reg(0x5E) << 8));
    return when + kSample;
  }
  /// Bytes from the firmware without a stop bit.
  [[nodiscard]] int bad_bytes() const { return bus.framing_errors(); }
  int count_triggers(uint8_t address, double from_ms) const {
    return static_cast<int>(std::count_if(triggers.begin(), triggers.end(), [&](const auto& t) {
      return t.second == address && t.first >= from_ms;
    }));
  }
};

/// The firmware with its sonar bus attached from power-on.
struct SonarRig {
  std::unique_ptr<Firmware> f = std::make_unique<Firmware>(MECANUM_FIRMWARE_ELF);
  std::unique_ptr<SonarPins> pins;
  SonarPins& bus;
  // The pins attach after simavr's power-on reset (the first instructions; cycle timers
  // registered before it are lost), long before the firmware first talks on the bus.
  SonarRig() : pins((f->run_ms(0.05), std::make_unique<SonarPins>(*f))), bus(*pins) {
    f->run_ms(30);
    EXPECT_NE(f->output().find("[VER:mecanum-fw"), std::string::npos) << f->output();
    f->take_output();
  }
};

/// The last complete status report in `out`, from '<' to '>'.
std::string last_report(const std::string& out) {
  const std::size_t end = out.rfind(">\r\n");
  if (end == std::string::npos) return "";
  const std::size_t begin = out.rfind('<', end);
  return begin == std::string::npos ? "" : out.substr(begin, end - begin + 1);
}

}  // namespace

TEST(FwSimavrSonar, RangesAppearInTheStatusReportAndADeadSensorIsSkipped) {
  SonarRig rig;
  auto& f = rig.f;
  auto& bus = rig.bus;
  bus.cm = {{0x11, 42}, {0x12, 150}, {0x13, 0xFFFF}, {0x14, 299}};
  f->run_ms(1000);
  f->send("?");
  f->run_ms(40);
  std::string r = last_report(f->take_output());
  std::printf("sonar report: %s\n", r.c_str());
  EXPECT_NE(r.find("|U:420,1500,0,2990|UA:"), std::string::npos) << r;
  EXPECT_EQ(bus.bad_bytes(), 0);
  // The firmware's round robin: in address order, >= 35 ms between triggers.
  ASSERT_GE(bus.triggers.size(), 16u);
  for (std::size_t k = 1; k < bus.triggers.size(); ++k) {
    EXPECT_EQ(bus.triggers[k].second, 0x11 + (bus.triggers[0].second - 0x11 + k) % 4) << k;
    EXPECT_GE(bus.triggers[k].first - bus.triggers[k - 1].first, 35.0 - 0.1) << k;
  }
  // 0x13 falls silent: dead within three missed rounds, then only re-probed (every 2 s).
  bus.cm.erase(0x13);
  const double silent = f->time_ms();
  f->run_ms(1000);
  f->send("?");
  f->run_ms(40);
  r = last_report(f->take_output());
  EXPECT_NE(r.find("|U:420,1500,-1,2990|UA:"), std::string::npos) << r;
  const double dead = f->time_ms();
  f->run_ms(3000);
  EXPECT_LE(bus.count_triggers(0x13, dead), 2);
  EXPECT_GE(bus.count_triggers(0x11, dead), 10);
  (void)silent;
}

TEST(FwSimavrSonar, EStopAndControlPeriodWhileTheBusIsBusy) {
  SonarRig rig;
  auto& f = rig.f;
  auto& bus = rig.bus;
  bus.cm = {{0x11, 42}, {0x12, 150}, {0x13, 80}, {0x14, 299}};
  f->motors = true;
  drive(*f, "V 300 0 0\n", 300);
  f->probe_pc = f->symbol("_ZN6motors3set");
  f->probe_hits.clear();
  drive(*f, "V 300 0 0\n", 500);
  const double worst = longest_control_period(*f);
  std::printf("longest control period while the sonar bus is busy: %.2f ms\n", worst);
  EXPECT_LE(worst, 11.0);
  ASSERT_FALSE(all_zero(*f));
  // '!' at several phases of the bus traffic: PWM off within 2 ms every time.
  for (int k = 0; k < 5; ++k) {
    f->run_ms(7.3);
    f->send("$X\nV 300 0 0\n");
    f->run_ms(300);
    ASSERT_FALSE(all_zero(*f)) << k;
    f->clear_fed();
    f->send("!");
    const double bang = f->time_ms();
    const double off = run_until_stopped(*f, 10);
    ASSERT_GT(off, 0) << k;
    EXPECT_LE(off - bang, 2.0) << k;
  }
  EXPECT_GE(bus.triggers.size(), 20u);
  EXPECT_EQ(bus.bad_bytes(), 0);
  // Stack headroom with everything running (driving, reports, the bus, E-stops): the deepest
  // stack (sampled every 2 us) stays far above the static RAM's end (.data + .bss + .noinit).
  const int static_end = static_cast<int>(f->symbol("_end", true) & 0xFFFF);
  std::printf("stack: deepest SP 0x%03x, static RAM ends at 0x%03x: %d bytes of headroom\n",
              bus.min_sp, static_end, bus.min_sp - static_end);
  RecordProperty("stack_headroom_bytes", bus.min_sp - static_end);
  EXPECT_GE(bus.min_sp - static_end, 512);
}

// The software UART's interrupts, measured while the bus is busy (a frame out every ~36 ms,
// answers in): TIMER0_COMPB runs once per bit (every 833 cycles at 19200 baud), PCINT2 once per
// received start bit (and for motor 1's encoder). Budget: each at most 200 cycles (24 % of a bit):
// one of them delaying the other (or an encoder or radio interrupt of <= 80 cycles waiting behind
// it) still samples a received bit within 0.35 bit of its middle, and '!' waits 12.5 us at most.
TEST(FwSimavrSonar, SoftUartInterruptsStayWithinTheirBudget) {
  SonarRig rig;
  auto& f = rig.f;
  rig.bus.cm = {{0x11, 42}, {0x12, 150}, {0x13, 80}, {0x14, 299}};
  long bit_isr = 0, start_isr = 0;
  int bits = 0, starts = 0;
  const double end = f->time_ms() + 400;
  while (f->time_ms() < end) {
    const long c = cycles_of_next_isr(*f, 15, 16000 * 50);  // TIMER0_COMPB
    if (c > 0) bit_isr = std::max(bit_isr, c), ++bits;
    if (bits % 8 == 0) {
      const long p = cycles_of_next_isr(*f, 5, 16000 * 50);  // PCINT2
      if (p > 0) start_isr = std::max(start_isr, p), ++starts;
    }
  }
  std::printf(
      "soft UART: bit ISR (TIMER0_COMPB) worst %ld cycles of %d, start-bit ISR (PCINT2) "
      "worst %ld cycles of %d\n",
      bit_isr, bits, start_isr, starts);
  RecordProperty("soft_uart_bit_isr_cycles", static_cast<int>(bit_isr));
  RecordProperty("soft_uart_start_isr_cycles", static_cast<int>(start_isr));
  ASSERT_GE(bits, 200);
  ASSERT_GE(starts, 10);
  EXPECT_LE(bit_isr, 200);
  EXPECT_LE(start_isr, 200);
  EXPECT_EQ(rig.bus.bad_bytes(), 0);
}
