#include "uart.h"

#include <avr/interrupt.h>
#include <avr/io.h>

namespace {

// Power-of-two sizes: index wrap is a mask. 64 bytes hold three full
// commands, so a 21-byte command every 10 ms never overruns.
constexpr uint8_t kRxSize = 64, kTxSize = 128;
volatile uint8_t rx_buf[kRxSize], tx_buf[kTxSize];
volatile uint8_t rx_head, rx_tail, tx_head, tx_tail;
volatile uint16_t rx_overruns;

}  // namespace

ISR(USART_RX_vect) {
  const uint8_t c = UDR0;
  const uint8_t next = static_cast<uint8_t>((rx_head + 1) & (kRxSize - 1));
  if (next == rx_tail) {
    ++rx_overruns;
    return;
  }
  rx_buf[rx_head] = c;
  rx_head = next;
}

ISR(USART_UDRE_vect) {
  if (tx_head == tx_tail) {
    UCSR0B &= static_cast<uint8_t>(~_BV(UDRIE0));
    return;
  }
  UDR0 = tx_buf[tx_tail];
  tx_tail = static_cast<uint8_t>((tx_tail + 1) & (kTxSize - 1));
}

namespace uart {

void init() {
  UCSR0A = _BV(U2X0);
  UBRR0H = 0;
  UBRR0L = 34;                         // 16 MHz / (8 * (34 + 1)) = 57143 baud
  UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);  // 8N1
  UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);
}

bool read(uint8_t& c) {
  if (rx_head == rx_tail) return false;
  c = rx_buf[rx_tail];
  rx_tail = static_cast<uint8_t>((rx_tail + 1) & (kRxSize - 1));
  return true;
}

void write(uint8_t c) {
  const uint8_t next = static_cast<uint8_t>((tx_head + 1) & (kTxSize - 1));
  while (next == tx_tail) {
  }  // the UDRE interrupt drains one byte every 174 us
  tx_buf[tx_head] = c;
  tx_head = next;
  UCSR0B |= _BV(UDRIE0);
}

uint16_t overruns() {
  const uint8_t sreg = SREG;
  cli();
  const uint16_t n = rx_overruns;
  SREG = sreg;
  return n;
}

}  // namespace uart
