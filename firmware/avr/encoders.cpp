#include "encoders.h"

#include <avr/interrupt.h>
#include <avr/io.h>

namespace {

// delta[(old << 2) | new]: +1 / -1 for a valid step, 0 for none or a skipped state.
const int8_t kStep[16] = {0, 1, -1, 0, -1, 0, 0, 1, 1, 0, 0, -1, 0, -1, 1, 0};

volatile int16_t count16[4];
volatile uint8_t last_d, last_c;  // previous pin states (PIND, PINC)
int16_t seen16[4];
int32_t total[4];

}  // namespace

// Motor 1 on PD4/PD5.
ISR(PCINT2_vect) {
  const uint8_t now = static_cast<uint8_t>((PIND >> 4) & 3);
  count16[0] = static_cast<int16_t>(count16[0] + kStep[(last_d << 2) | now]);
  last_d = now;
}

// Motors 2..4 on PC0/1, PC2/3, PC4/5: one port read serves all three.
ISR(PCINT1_vect) {
  const uint8_t now = PINC;
  const uint8_t old = last_c;
  last_c = now;
  count16[1] = static_cast<int16_t>(count16[1] + kStep[((old & 3) << 2) | (now & 3)]);
  count16[2] = static_cast<int16_t>(count16[2] + kStep[(old & 0x0C) | ((now >> 2) & 3)]);
  count16[3] = static_cast<int16_t>(count16[3] + kStep[((old >> 2) & 0x0C) | ((now >> 4) & 3)]);
}

namespace encoders {

void init() {
  DDRD &= static_cast<uint8_t>(~(_BV(PD4) | _BV(PD5)));
  DDRC &= static_cast<uint8_t>(~0x3F);
  PORTD |= _BV(PD4) | _BV(PD5);  // pull-ups for open-collector encoders
  PORTC |= 0x3F;
  last_d = static_cast<uint8_t>((PIND >> 4) & 3);
  last_c = PINC;
  PCMSK2 = _BV(PCINT20) | _BV(PCINT21);
  PCMSK1 = 0x3F;  // PCINT8..13
  PCICR = _BV(PCIE2) | _BV(PCIE1);
}

void read(int32_t counts[4]) {
  int16_t now[4];
  cli();  // one consistent snapshot; the ISRs wait at most a few cycles
  for (uint8_t i = 0; i < 4; ++i) now[i] = count16[i];
  sei();
  for (uint8_t i = 0; i < 4; ++i) {
    total[i] += static_cast<int16_t>(now[i] - seen16[i]);  // wraps correctly while < 32768 per tick
    seen16[i] = now[i];
    counts[i] = total[i];
  }
}

}  // namespace encoders
