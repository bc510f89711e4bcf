// The real firmware ELF in simavr (ATmega328P @ 16 MHz): legacy command to
// PWM, closed PI loop on simulated encoders, watchdog, garbage, throughput,
// and cycle budgets of the encoder ISR and the control tick.
#include <gtest/gtest.h>

#include <cstdio>

#include "avr_sim.hpp"

using avrsim::Firmware;

namespace {

constexpr uint16_t TCCR1A = 0x80, TCCR1B = 0x81, TCCR2A = 0xB0, TCCR2B = 0xB1;

std::unique_ptr<Firmware> booted() {
  auto f = std::make_unique<Firmware>(MECANUM_FIRMWARE_ELF);
  f->run_ms(30);  // start-up; bytes sent before RXEN would be dropped by simavr
  EXPECT_NE(f->output().find("[VER:mecanum-fw"), std::string::npos) << f->output();
  f->take_output();
  return f;
}

/// Cycles of one call of the function at `symbol`: from its entry to the
/// return address it finds on the stack (interrupts during the call included).
long cycles_of_next_call(Firmware& f, const char* symbol) {
  const uint32_t entry = f.symbol(symbol);
  if (!f.run_until_pc(entry, 16000 * 20)) return -1;
  const uint16_t sp = static_cast<uint16_t>(f.reg(0x5D) | (f.reg(0x5E) << 8));
  const uint32_t ret = static_cast<uint32_t>((f.reg(sp + 1) << 8) | f.reg(sp + 2)) * 2;
  const auto start = f.avr()->cycle;
  if (!f.run_until_pc(ret, 200000)) return -1;
  return static_cast<long>(f.avr()->cycle - start);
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
  const uint32_t vector = 4 * 4;  // PCINT1 is vector 4, 4 bytes per entry
  long isr_cycles = -1;
  for (int attempt = 0; attempt < 3 && isr_cycles < 0; ++attempt) {
    f->set_pin('C', 0, attempt % 2 == 0 ? 1 : 0);
    if (!f->run_until_pc(vector, 2000)) continue;
    const auto start = f->avr()->cycle;
    for (int guard = 0; guard < 500; ++guard) {
      const bool reti = f->word_at(f->avr()->pc) == 0x9518;
      avr_run(f->avr());
      if (reti) {
        isr_cycles = static_cast<long>(f->avr()->cycle - start) + 4;  // + hardware entry
        break;
      }
    }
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
    const long c = cycles_of_next_call(*f, "VehicleCore7control");
    ASSERT_GT(c, 0) << "control tick not observed";
    worst = std::max(worst, c);
  }
  RecordProperty("control_tick_cycles", static_cast<int>(worst));
  std::printf("control tick (VehicleCore::control, worst of 5, incl. interrupts): %ld cycles\n",
              worst);
  EXPECT_LE(worst, 3000);

  // The whole 10 ms slot's work (control + float odometry + telemetry check), for the record.
  const long all = cycles_of_next_call(*f, "VehicleCore4tick");
  ASSERT_GT(all, 0);
  RecordProperty("whole_tick_cycles", static_cast<int>(all));
  std::printf(
      "whole tick (control + odometry + telemetry check): %ld cycles = %.2f ms of the 10 ms slot\n",
      all, all / 16000.0);
  EXPECT_LT(all, 16000 * 5);  // well inside the 10 ms slot
}

TEST(FwSimavr, SettingsPersistInEepromAndInvalidEepromLoadsDefaults) {
  Firmware f(MECANUM_FIRMWARE_ELF);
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

TEST(FwSimavr, HeartbeatLedBlinksAt1Hz) {
  auto f = booted();
  int toggles = 0;
  bool last = f->reg(0x25) & (1 << 5);
  for (int k = 0; k < 250; ++k) {  // 2.5 s
    f->run_ms(10);
    const bool now = f->reg(0x25) & (1 << 5);
    toggles += now != last;
    last = now;
  }
  EXPECT_GE(toggles, 4);  // every 0.5 s
  EXPECT_LE(toggles, 6);
}
