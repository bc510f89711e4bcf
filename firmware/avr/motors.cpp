#include "motors.h"

#include <avr/interrupt.h>
#include <avr/io.h>

namespace motors {

volatile uint8_t estop_flag;

void init() {
  // Outputs: PWM pins PD3, PB3, PB1, PB2; direction pins PD2, PB4, PB0, PD7.
  DDRD |= _BV(PD3) | _BV(PD2) | _BV(PD7);
  DDRB |= _BV(PB3) | _BV(PB1) | _BV(PB2) | _BV(PB4) | _BV(PB0);
  // Timer2: phase-correct PWM (WGM20), non-inverting on OC2A and OC2B, clk/1.
  TCCR2A = _BV(COM2A1) | _BV(COM2B1) | _BV(WGM20);
  TCCR2B = _BV(CS20);
  // Timer1: phase-correct 8-bit PWM (WGM10), non-inverting on OC1A and OC1B, clk/1.
  TCCR1A = _BV(COM1A1) | _BV(COM1B1) | _BV(WGM10);
  TCCR1B = _BV(CS10);
  OCR2B = OCR2A = 0;
  OCR1A = OCR1B = 0;
}

namespace {
uint8_t magnitude(int16_t d) {
  if (d < 0) d = static_cast<int16_t>(-d);
  return d > 255 ? 255 : static_cast<uint8_t>(d);
}
void dir(volatile uint8_t& port, uint8_t bit, bool positive) {
  if (positive)
    port |= _BV(bit);
  else
    port &= static_cast<uint8_t>(~_BV(bit));
}
}  // namespace

void set(const int16_t duty[4]) {
  const uint8_t o1 = magnitude(duty[0]), o2 = magnitude(duty[1]), o3 = magnitude(duty[2]),
                o4 = magnitude(duty[3]);
  const uint8_t sreg = SREG;
  cli();  // an E-stop arriving now must not be overwritten by this tick's duty
  if (estop_flag) {
    SREG = sreg;
    return;
  }
  dir(PORTD, PD2, duty[0] >= 0);
  dir(PORTB, PB4, duty[1] >= 0);
  dir(PORTB, PB0, duty[2] >= 0);
  dir(PORTD, PD7, duty[3] >= 0);
  OCR2B = o1;  // motor 1, pin 3
  OCR2A = o2;  // motor 2, pin 11
  OCR1A = o3;  // motor 3, pin 9
  OCR1B = o4;  // motor 4, pin 10
  SREG = sreg;
}

bool take_estop() {
  if (!estop_flag) return false;
  estop_flag = 0;
  return true;
}

}  // namespace motors
