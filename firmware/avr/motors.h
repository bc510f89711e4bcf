#pragma once
// PWM at 31.4 kHz (phase-correct 8-bit, prescaler 1 on Timer1 and Timer2 —
// the vendor's set-up, above hearing) and direction pins for the four motors.
#include <avr/io.h>
#include <stdint.h>

namespace motors {

/// Set by estop_from_isr(); while set, set() leaves the outputs off.
extern volatile uint8_t estop_flag;

void init();
/// Signed duty per channel, -255..255 (0 = off). Ignored while an E-stop from
/// the interrupt has not yet been taken by the main loop.
void set(const int16_t duty[4]);
/// From the UART receive interrupt: every PWM output 0 now. The 16-bit OCR1x
/// writes share Timer1's TEMP register with set(), which runs with interrupts off.
inline void estop_from_isr() {
  OCR2A = 0;
  OCR2B = 0;
  OCR1A = 0;
  OCR1B = 0;
  estop_flag = 1;
}
/// True once after an E-stop from the interrupt (the main loop then latches the core).
bool take_estop();

}  // namespace motors
