// mecanum-fw main loop (grbl style): ISRs move bytes, count edges and take
// the real-time characters; all decisions happen here, in the portable core
// (firmware/core/vehicle_core.h). Nothing in the loop waits for I/O: the
// control tick has priority, and each other job in a pass is short.
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/wdt.h>

#include "clock.h"
#include "encoders.h"
#include "motors.h"
#include "pins.h"
#include "settings_store.h"
#include "soft_uart.h"
#include "uart.h"
#include "vehicle_core.h"

namespace {

class UartSink final : public mecanum_fw::Sink {
 public:
  void write(const char* s) override {
    while (*s) uart::put(static_cast<uint8_t>(*s++));
  }
  uint16_t room() const override { return uart::tx_room(); }
};

mecanum_fw::VehicleCore core;
UartSink sink;

/// The sonar bus master's port: the software UART on D6/D13.
class SonarWire final : public mecanum_fw::SonarPort {
 public:
  bool send(const uint8_t* bytes, uint8_t n) override { return soft_uart::send(bytes, n); }
  bool read(uint8_t& byte) override { return soft_uart::read(byte); }
};
SonarWire sonar_wire;

}  // namespace

// The reset cause, taken before anything else runs: .noinit survives the
// start-up code that clears .bss.
uint8_t reset_flags __attribute__((section(".noinit")));

// .init3 runs before .data/.bss are set up and before constructors. A
// watchdog reset leaves the watchdog running (at 16 ms): switch it off here.
// With the Arduino bootloader (optiboot) MCUSR is already cleared and the
// flags are passed in r2; without one, r2 holds whatever it held before the
// reset, so it is used only when MCUSR reads 0.
extern "C" void capture_reset_cause() __attribute__((naked, used, section(".init3")));
extern "C" void capture_reset_cause() {
  uint8_t f = MCUSR;
  if (!f) __asm__ __volatile__("mov %0, r2" : "=r"(f));
  reset_flags = f;
  MCUSR = 0;
  wdt_disable();
}

namespace {

/// Background work may start only this many ms before the next tick is due
/// (millis() has 1 ms steps, so 2 = at least 1 ms left): a received line is
/// parsed and executed in < 1 ms, a reply (a status report: < 2 ms) needs 3.
constexpr int32_t kJobSlackMs = 2, kOutputSlackMs = 3;

mecanum_fw::FStr reset_cause(uint8_t f) {
  if (f & _BV(WDRF)) return MFW_F("watchdog");
  if (f & _BV(BORF)) return MFW_F("brown-out");
  if (f & _BV(EXTRF)) return MFW_F("reset pin");
  return MFW_F("unknown");
}

}  // namespace

int main() {
  motors::init();
  encoders::init();  // before soft_uart::init(): both use PCMSK2
  clock::init();     // before soft_uart::init(): it runs the bit clock
  uart::init();
  soft_uart::init();  // D13 is the transceiver's direction (no heartbeat LED)
  mecanum_fw::Settings settings;
  const bool stored = settings_store::load(settings);
  sei();
  // Only a power-on starts unlatched: after any other reset (watchdog,
  // brown-out, reset pin, a crash) the vehicle may have been moving or in
  // E-stop, and must not accept motion until the host has seen why and sent $X.
  const bool power_on = reset_flags & _BV(PORF);
  core.begin(settings, clock::millis(), !power_on);
  sink.text(MFW_F("\r\n[VER:" MECANUM_FW_VERSION "]\r\n"));
  if (!stored) {
    sink.text(MFW_F("[MSG:defaults loaded]\r\n"));
    settings_store::save(core.settings());
  }
  if (!power_on) {
    sink.text(MFW_F("[MSG:reset by "));
    sink.text(reset_cause(reset_flags));
    sink.text(MFW_F(", alarm latched]\r\n"));
  }
  wdt_enable(WDTO_250MS);  // a hung loop resets the MCU (motors off at reset)

  uint32_t next_tick = clock::millis() + mecanum_fw::kTickMs;
  for (;;) {
    wdt_reset();
    if (motors::take_estop()) core.estop();  // the ISR already switched the motors off
    if (uart::take_status_request()) core.request_status();
    const uint32_t now = clock::millis();
    const int32_t ahead = static_cast<int32_t>(next_tick - now);
    if (ahead <= 0) {
      next_tick += mecanum_fw::kTickMs;
      if (static_cast<int32_t>(now - next_tick) > 0)
        next_tick = now + mecanum_fw::kTickMs;  // overrun: resync
      int32_t counts[4];
      int16_t pwm[4];
      encoders::read(counts);
      core.tick_control(now, counts, pwm);
      motors::set(pwm);  // before the odometry: encoders to PWM in ~0.2 ms
      core.tick_rest(now);
      continue;
    }
    settings_store::poll();
    if (ahead < kJobSlackMs) continue;   // a job now could delay the tick
    core.sonar().poll(now, sonar_wire);  // bounded: at most 16 bytes, one frame queued
    core.set_rx_overruns(uart::overruns());
    if (uart::available()) core.link_busy(now);  // unread bytes: a backlog, not a quiet link
    if (ahead >= kOutputSlackMs) core.poll(now, sink);
    if (static_cast<int32_t>(next_tick - clock::millis()) < kJobSlackMs) continue;
    // At most one line per pass; none while the reply queue is full (the
    // bytes wait in the receive buffer).
    uint8_t c;
    while (core.accepting() && uart::read(c)) {
      core.receive(static_cast<char>(c), now);
      if (c == '\n') break;
    }
    if (core.take_settings_changed()) settings_store::save(core.settings());
  }
}
