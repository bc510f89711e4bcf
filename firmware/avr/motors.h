#pragma once
// PWM at 31.4 kHz (phase-correct 8-bit, prescaler 1 on Timer1 and Timer2 —
// the vendor's set-up, above hearing) and direction pins for the four motors.
#include <stdint.h>

namespace motors {

void init();
/// Signed duty per channel, -255..255 (0 = off).
void set(const int16_t duty[4]);

}  // namespace motors
