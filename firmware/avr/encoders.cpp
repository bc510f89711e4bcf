#include "encoders.h"

#include <avr/interrupt.h>
#include <avr/io.h>

#include "soft_uart.h"

namespace {

// 8-bit edge counters: cheap to update in the ISR; the main loop reads them
// every 10 ms, when at most ~60 edges (600 mm/s) have passed, so wrap-around
// is resolved by the signed 8-bit difference.
volatile uint8_t count1, count2, count3, count4;
volatile uint8_t last_d, last_c;  // previous pin states (PIND, PINC)
uint8_t seen[4];
int32_t total[4];

}  // namespace

// Quadrature x4 without a table: for a single-bit change old -> new the step is
// +1 when new A differs from old B, else -1 (A leads B going forward:
// 00 -> 01 -> 11 -> 10, A = bit 0, B = bit 1 of each pair).

// Motor 1 on PD4/PD5; PD6 is the sonar bus (soft_uart.h: a start bit).
ISR(PCINT2_vect) {
  const uint8_t now = PIND;
  const uint8_t changed = static_cast<uint8_t>(now ^ last_d);
  const uint8_t fwd = static_cast<uint8_t>(now ^ (last_d >> 1));
  last_d = now;
  // D6 low: maybe a start bit. Not `changed`: PCINT22 is masked while a byte
  // is received, so last_d still holds the previous start bit's 0 and the
  // next start bit would look like no change (every second byte was lost).
  // on_pin_change() ignores a low level while it sends or receives.
  if (!(now & _BV(PD6))) soft_uart::on_pin_change(now);
  if (changed & 0x30) {
    if (fwd & 0x10)
      ++count1;
    else
      --count1;
  }
}

// Motors 2..4 on PC0/1, PC2/3, PC4/5: one port read serves all three.
ISR(PCINT1_vect) {
  const uint8_t now = PINC;
  const uint8_t changed = static_cast<uint8_t>(now ^ last_c);
  const uint8_t fwd = static_cast<uint8_t>(now ^ (last_c >> 1));
  last_c = now;
  if (changed & 0x03) {
    if (fwd & 0x01)
      ++count2;
    else
      --count2;
  }
  if (changed & 0x0C) {
    if (fwd & 0x04)
      ++count3;
    else
      --count3;
  }
  if (changed & 0x30) {
    if (fwd & 0x10)
      ++count4;
    else
      --count4;
  }
}

namespace encoders {

void init() {
  DDRD &= static_cast<uint8_t>(~(_BV(PD4) | _BV(PD5)));
  DDRC &= static_cast<uint8_t>(~0x3F);
  PORTD |= _BV(PD4) | _BV(PD5);  // pull-ups for open-collector encoders
  PORTC |= 0x3F;
  last_d = PIND;
  last_c = PINC;
  PCMSK2 = _BV(PCINT20) | _BV(PCINT21);
  PCMSK1 = 0x3F;  // PCINT8..13
  PCICR = _BV(PCIE2) | _BV(PCIE1);
}

void read(int32_t counts[4]) {
  // Single-byte reads are atomic on the AVR: no interrupt lock needed.
  const uint8_t now[4] = {count1, count2, count3, count4};
  for (uint8_t i = 0; i < 4; ++i) {
    total[i] += static_cast<int8_t>(static_cast<uint8_t>(now[i] - seen[i]));
    seen[i] = now[i];
    counts[i] = total[i];
  }
}

}  // namespace encoders
