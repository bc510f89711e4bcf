#pragma once
// Quadrature decoding of the four encoders in pin-change interrupts: every
// edge of A and B counts (x4). ISR counters are 8 bit (cheap to update); the
// main loop extends them to 32 bit every control tick.
#include <stdint.h>

namespace encoders {

void init();
/// Cumulative counts per channel (32 bit, extended from the ISR counters).
void read(int32_t counts[4]);

}  // namespace encoders
