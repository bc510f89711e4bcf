// mecanum-fw main loop (grbl style): ISRs move bytes and count edges; all
// decisions happen here, in the portable core (firmware/core/vehicle_core.h).
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/wdt.h>

#include "clock.h"
#include "encoders.h"
#include "motors.h"
#include "pins.h"
#include "settings_store.h"
#include "uart.h"
#include "vehicle_core.h"

namespace {

class UartSink final : public mecanum_fw::Sink {
 public:
  void write(const char* s) override {
    while (*s) uart::write(static_cast<uint8_t>(*s++));
  }
};

mecanum_fw::VehicleCore core;
UartSink sink;

}  // namespace

int main() {
  // A watchdog reset leaves the watchdog running: switch it off before anything else.
  MCUSR = 0;
  wdt_disable();
  MECANUM_LED_DDR |= _BV(MECANUM_LED_BIT);
  motors::init();
  encoders::init();
  clock::init();
  uart::init();
  mecanum_fw::Settings settings;
  const bool stored = settings_store::load(settings);
  sei();
  core.begin(settings, clock::millis());
  sink.write("\r\n[VER:");
  sink.write(mecanum_fw::kVersion);
  sink.line("]");
  if (!stored) sink.line("[MSG:defaults loaded]");
  wdt_enable(WDTO_250MS);  // a hung loop resets the MCU (motors off at reset)

  uint32_t next_tick = clock::millis() + mecanum_fw::kTickMs;
  uint8_t heartbeat = 0;
  for (;;) {
    wdt_reset();
    uint8_t c;
    while (uart::read(c)) core.receive(static_cast<char>(c), clock::millis(), sink);
    const uint32_t now = clock::millis();
    if (static_cast<int32_t>(now - next_tick) < 0) continue;
    next_tick += mecanum_fw::kTickMs;
    if (static_cast<int32_t>(now - next_tick) > 0)
      next_tick = now + mecanum_fw::kTickMs;  // overrun: resync
    int32_t counts[4];
    int16_t pwm[4];
    encoders::read(counts);
    core.tick(now, counts, pwm, sink);
    motors::set(pwm);
    if (core.take_settings_changed()) settings_store::save(core.settings());
    if (++heartbeat >= 50) {  // 1 Hz blink: the loop is alive
      heartbeat = 0;
      MECANUM_LED_PORT ^= _BV(MECANUM_LED_BIT);
    }
  }
}
