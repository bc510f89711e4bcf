#pragma once
// Half-duplex software UART for the sonar bus (RS485, 19200 8N1) on the one
// free pin, D6 = PD6, with D13 = PB5 driving the transceiver's DE and /RE
// (docs/hardware.md). The hardware UART stays with the radio.
//
// Timing without a timer of its own: Timer1 and Timer2 make the motor PWM and
// Timer0 the millisecond clock (CTC, 250 kHz, 0..249), so the bit clock is
// Timer0's second compare unit (OCR0B, TIMER0_COMPB): a bit is 13 counts
// (52 us, 19231 baud, +0.16 %). A start bit is found by the pin-change
// interrupt of PD6 (PCINT22, shared with motor 1's encoder in PCINT2_vect,
// which calls on_pin_change()); the byte is then sampled in the middle of
// each bit. Each interrupt does a few dozen cycles (one bit), so the radio's
// '!' and the encoders wait at most that long.
#include <avr/io.h>
#include <stdint.h>

namespace soft_uart {

void init();
/// Starts sending n <= 8 bytes (drives the bus, listens again after the last
/// stop bit); false, nothing sent, while a frame is still going out.
bool send(const uint8_t* bytes, uint8_t n);
/// The next received byte; false when none is waiting.
bool read(uint8_t& byte);
/// Bytes lost: receive buffer full, or a missing stop bit.
uint8_t errors();

/// From PCINT2_vect when PD6 changed (the ISR's own pin snapshot).
void on_pin_change(uint8_t pind);

}  // namespace soft_uart
