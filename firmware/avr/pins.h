#pragma once
// Pin map of the Nexus 4WD board (DIGEST 1, Table 3-1), ATmega328P @ 16 MHz.
//
//   channel  PWM (timer output)     DIR        encoder A/B (pin-change interrupt)
//   motor 1  D3  = PD3 (OC2B)       D2  = PD2  D4/D5   = PD4/PD5 (PCINT20/21, PCIE2)
//   motor 2  D11 = PB3 (OC2A)       D12 = PB4  D14/D15 = PC0/PC1 (PCINT8/9,   PCIE1)
//   motor 3  D9  = PB1 (OC1A)       D8  = PB0  D16/D17 = PC2/PC3 (PCINT10/11, PCIE1)
//   motor 4  D10 = PB2 (OC1B)       D7  = PD7  D18/D19 = PC4/PC5 (PCINT12/13, PCIE1)
//   UART RX0/TX1 = PD0/PD1 (HC-05 radio).
//   sonar bus (RS485): D6 = PD6 both RO and DI of the transceiver (a software
//   UART, soft_uart.h), D13 = PB5 its DE and /RE (high = transmit); the board's
//   LED on D13 therefore shows bus traffic; without the sonar bus (the
//   default build) D13 blinks the 1 Hz heartbeat (docs/hardware.md).
// DIR high = positive command; the channel sign setting ($14) flips a channel.

#include <avr/io.h>
