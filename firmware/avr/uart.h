#pragma once
// Interrupt-driven UART0 at 57600 8N1 (U2X, UBRR 34: -0.8 % error) with ring
// buffers. The receive interrupt picks off the real-time characters before
// the buffer (grbl's way): '!' switches the motors off inside the interrupt
// and '?' sets a flag, so neither waits behind unread bytes. Nothing here
// ever waits: a full transmit buffer drops (the core checks room() first).
#include <stdint.h>

namespace uart {

void init();
/// Next received byte; false when none is waiting. After bytes were lost to a
/// full buffer, a 0x00 marker precedes the next byte, so the line they
/// belonged to is dropped (error:9) instead of being parsed with a gap.
bool read(uint8_t& c);
/// True while received bytes wait in the buffer.
bool available();
/// Queues a byte; drops it (and counts) when the transmit buffer is full.
void put(uint8_t c);
/// Free bytes in the transmit buffer.
uint8_t tx_room();
/// True once after a '?' arrived.
bool take_status_request();
/// Bytes dropped because the receive buffer was full.
uint16_t overruns();

}  // namespace uart
