#include "uart.h"

#include <avr/interrupt.h>
#include <avr/io.h>

#include "motors.h"

namespace {

// Power-of-two sizes: index wrap is a mask. 64 bytes hold three full
// commands, so a 21-byte command every 10 ms never overruns; 256 bytes of
// transmit hold the longest status report (210) with room to spare, and the
// indices wrap by themselves.
constexpr uint8_t kRxSize = 64;
constexpr uint8_t kLostMark = 0x00;  // never valid in a line: drops it (error:9)
volatile uint8_t rx_buf[kRxSize], tx_buf[256];
volatile uint8_t rx_head, rx_tail, tx_head, tx_tail;
volatile uint8_t status_request, rx_lost;
volatile uint16_t rx_overruns;

}  // namespace

ISR(USART_RX_vect) {
  const uint8_t c = UDR0;
  // Real-time characters act here, even when the buffer is full or a line
  // is being dropped: the E-stop reaches the motors within this interrupt.
  if (c == '!') {
    motors::estop_from_isr();
    return;
  }
  if (c == '?') {
    status_request = 1;
    return;
  }
  uint8_t next = static_cast<uint8_t>((rx_head + 1) & (kRxSize - 1));
  if (rx_lost) {  // bytes were lost: the marker first, so the damaged line is dropped
    const uint8_t after = static_cast<uint8_t>((next + 1) & (kRxSize - 1));
    if (next == rx_tail || after == rx_tail) {
      ++rx_overruns;
      return;
    }
    rx_buf[rx_head] = kLostMark;
    rx_head = next;
    next = after;
    rx_lost = 0;
  } else if (next == rx_tail) {
    ++rx_overruns;
    rx_lost = 1;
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
  tx_tail = static_cast<uint8_t>(tx_tail + 1);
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

bool available() {
  return rx_head != rx_tail;
}

void put(uint8_t c) {
  const uint8_t next = static_cast<uint8_t>(tx_head + 1);
  if (next == tx_tail) return;  // full: never wait (the core checks tx_room() first)
  tx_buf[tx_head] = c;
  tx_head = next;
  UCSR0B |= _BV(UDRIE0);
}

uint8_t tx_room() {
  return static_cast<uint8_t>(tx_tail - tx_head - 1);
}

bool take_status_request() {
  if (!status_request) return false;
  status_request = 0;  // a byte: no lock needed against the ISR setting it again
  return true;
}

uint16_t overruns() {
  const uint8_t sreg = SREG;
  cli();
  const uint16_t n = rx_overruns;
  SREG = sreg;
  return n;
}

}  // namespace uart
