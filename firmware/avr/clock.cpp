#include "clock.h"

#include <avr/interrupt.h>
#include <avr/io.h>

namespace {
volatile uint32_t ms;
}

ISR(TIMER0_COMPA_vect) {
  ++ms;
}

namespace clock {

void init() {
  TCCR0A = _BV(WGM01);             // CTC
  TCCR0B = _BV(CS01) | _BV(CS00);  // clk/64: 250 kHz
  OCR0A = 249;                     // 250 counts = 1 ms
  TIMSK0 = _BV(OCIE0A);
}

uint32_t millis() {
  const uint8_t sreg = SREG;
  cli();  // 32-bit read must not tear
  const uint32_t t = ms;
  SREG = sreg;
  return t;
}

}  // namespace clock
