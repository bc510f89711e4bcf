#pragma once
// Quadrature decoding of the four encoders in pin-change interrupts: every
// edge of A and B counts (x4), decoded by a 16-entry table indexed by the
// previous and the new AB state. ISR counters are 16 bit (cheap to update);
// the main loop extends them to 32 bit every control tick.
#include <stdint.h>

namespace encoders {

void init();
/// Cumulative counts per channel (32 bit, extended from the ISR counters).
void read(int32_t counts[4]);

}  // namespace encoders
