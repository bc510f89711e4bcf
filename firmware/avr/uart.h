#pragma once
// Interrupt-driven UART0 at 57600 8N1 (U2X, UBRR 34: -0.8 % error) with ring
// buffers. The ISRs only move bytes; parsing happens in the main loop.
#include <stdint.h>

namespace uart {

void init();
/// Next received byte; false when none is waiting.
bool read(uint8_t& c);
/// Queues a byte; waits (bounded by the line rate) while the buffer is full.
void write(uint8_t c);
/// Bytes dropped because the receive buffer was full (diagnostics).
uint16_t overruns();

}  // namespace uart
