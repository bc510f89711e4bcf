#include "soft_uart.h"

#include <avr/interrupt.h>

namespace {

constexpr uint8_t kRxBit = _BV(PD6), kDirBit = _BV(PB5);
constexpr uint8_t kTop = 250;      // Timer0 counts 0..249 (clock.cpp)
constexpr uint8_t kBitTicks = 13;  // 52 us at 4 us per count
constexpr uint8_t kRxSize = 16;    // power of two: a sonar answer is 8 bytes

volatile uint8_t tx_buf[8], tx_len, tx_pos;
volatile uint8_t rx_buf[kRxSize], rx_head, rx_tail;
volatile uint8_t shift, bit;  // the byte in flight and its bit (0 = start)
volatile uint8_t sending, receiving, lost;

/// Timer0 count `ticks` after `from`, modulo the period. In 16 bits: OCR0B +
/// 13 and TCNT0 + 19 pass 255 near the end of the period (in 8 bits they
/// wrapped there and the bit clock slipped by half a bit).
uint8_t ahead(uint8_t from, uint8_t ticks) {
  const uint16_t t = static_cast<uint16_t>(from + ticks);
  return static_cast<uint8_t>(t >= kTop ? t - kTop : t);
}

uint8_t after(uint8_t ticks) {
  return ahead(OCR0B, ticks);
}

void listen() {
  // Transceiver to receive; PD6 an input with its pull-up (the idle level
  // while the transceiver's output is high-impedance), armed for a start bit.
  PORTB &= static_cast<uint8_t>(~kDirBit);
  DDRD &= static_cast<uint8_t>(~kRxBit);
  PORTD |= kRxBit;
  PCMSK2 |= _BV(PCINT22);
}

}  // namespace

ISR(TIMER0_COMPB_vect) {
  OCR0B = after(kBitTicks);
  if (sending) {
    const uint8_t b = bit++;
    if (b == 0) {
      PORTD &= static_cast<uint8_t>(~kRxBit);  // start bit
    } else if (b <= 8) {
      if (shift & 1)
        PORTD |= kRxBit;
      else
        PORTD &= static_cast<uint8_t>(~kRxBit);
      shift = static_cast<uint8_t>(shift >> 1);
    } else if (b == 9) {
      PORTD |= kRxBit;             // stop bit
    } else if (tx_pos < tx_len) {  // the stop bit is over: next byte, its start bit now
      shift = tx_buf[tx_pos++];
      bit = 1;
      PORTD &= static_cast<uint8_t>(~kRxBit);
    } else {
      sending = 0;
      TIMSK0 &= static_cast<uint8_t>(~_BV(OCIE0B));
      listen();
    }
    return;
  }
  // Receiving: called in the middle of data bits 1..8, then of the stop bit.
  const uint8_t b = bit++;
  if (b < 8) {
    shift = static_cast<uint8_t>(shift >> 1);
    if (PIND & kRxBit) shift |= 0x80;
    return;
  }
  const uint8_t next = static_cast<uint8_t>((rx_head + 1) & (kRxSize - 1));
  if (!(PIND & kRxBit) || next == rx_tail) {
    ++lost;  // framing error or full: the sonar decoder's checksum drops the frame
  } else {
    rx_buf[rx_head] = shift;
    rx_head = next;
  }
  receiving = 0;
  TIMSK0 &= static_cast<uint8_t>(~_BV(OCIE0B));
  PCMSK2 |= _BV(PCINT22);  // the next start bit
}

namespace soft_uart {

void on_pin_change(uint8_t pind) {
  if (sending || receiving || (pind & kRxBit)) return;  // not a start bit's falling edge
  // Now (within a few us of the edge) + 1.5 bits = the middle of data bit 1.
  OCR0B = ahead(TCNT0, kBitTicks + kBitTicks / 2);
  receiving = 1;
  bit = 0;
  PCMSK2 &= static_cast<uint8_t>(~_BV(PCINT22));
  TIFR0 = _BV(OCF0B);
  TIMSK0 |= _BV(OCIE0B);
}

void init() {
  DDRB |= kDirBit;
  listen();
  PCICR |= _BV(PCIE2);
}

bool send(const uint8_t* bytes, uint8_t n) {
  if (sending || receiving || n == 0 || n > sizeof tx_buf) return false;
  for (uint8_t i = 0; i < n; ++i) tx_buf[i] = bytes[i];
  const uint8_t sreg = SREG;
  cli();
  PCMSK2 &= static_cast<uint8_t>(~_BV(PCINT22));
  PORTD |= kRxBit;  // idle high, then drive
  DDRD |= kRxBit;
  PORTB |= kDirBit;  // transceiver to transmit
  tx_len = n;
  tx_pos = 1;
  shift = bytes[0];
  bit = 0;
  sending = 1;
  OCR0B = ahead(TCNT0, 2);  // the start bit in 8 us
  TIFR0 = _BV(OCF0B);
  TIMSK0 |= _BV(OCIE0B);
  SREG = sreg;
  return true;
}

bool read(uint8_t& byte) {
  if (rx_head == rx_tail) return false;
  byte = rx_buf[rx_tail];
  rx_tail = static_cast<uint8_t>((rx_tail + 1) & (kRxSize - 1));
  return true;
}

uint8_t errors() {
  return lost;
}

}  // namespace soft_uart
