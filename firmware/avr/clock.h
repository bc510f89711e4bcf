#pragma once
// Millisecond clock on Timer0 (CTC, clk/64, 1 kHz). The ISR only counts;
// the 10 ms control tick runs in the main loop.
#include <stdint.h>

namespace clock {

void init();
uint32_t millis();

}  // namespace clock
