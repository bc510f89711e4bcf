#pragma once
// Timer0 as on the chip, for simavr 1.6 (used by the AVR runner and the
// firmware tests' harness; needs the simavr headers). Two of simavr's
// departures from the ATmega328P matter to the firmware's software UART (the
// sonar bus), which shares Timer0 with the millisecond clock:
//
// TIFR0: the chip clears only the flags written as 1; simavr clears every
// pending Timer0 flag on any write. The UART's `TIFR0 = _BV(OCF0B)` (in the
// start-bit interrupt, when COMPA may be pending behind it) then lost a
// millisecond of the clock: a control period of 11 ms, and the clock 1 ms
// behind for good. Found by the FwSimavrSonar tests on the pin-level bus.
//
// OCR0B: simavr restarts a CTC timer's period whenever an OCR register is written
// (avr_timer_write_ocr reconfigures the timer); the chip does not: its compare
// unit B simply matches when TCNT0 next equals OCR0B. The firmware's software
// UART (the sonar bus) rewrites OCR0B every bit, so this takes over OCR0B's
// writes and raises TIMER0_COMPB as the chip would (Timer0: CTC, 250 counts).

extern "C" {
#include <avr_timer.h>
#include <sim_avr.h>
#include <sim_cycle_timers.h>
#include <sim_interrupts.h>
}

#include <stdexcept>

namespace mecanum::sim {

class Timer0AsOnTheChip {
 public:
  static constexpr avr_io_addr_t kOcr0b = 0x48, kTifr0 = 0x35;
  static constexpr unsigned kTop = 250;  ///< Timer0's period in counts (firmware/avr/clock.cpp)

  explicit Timer0AsOnTheChip(avr_t* avr) {
    auto& w = avr->io[AVR_DATA_TO_IO(kOcr0b)].w;
    // simavr registers an OCR's write handler with its comparator (not the
    // timer) as the parameter; the timer is the comparator's parent.
    auto* comp = static_cast<avr_timer_comp_t*>(w.param);
    if (comp == nullptr || comp->r_ocr != kOcr0b || &comp->timer->comp[AVR_TIMER_COMPB] != comp)
      throw std::runtime_error("simavr: OCR0B's write handler is not Timer0's comparator B");
    timer_ = comp->timer;
    w.c = on_write;
    w.param = this;
    auto& f = avr->io[AVR_DATA_TO_IO(kTifr0)].w;
    if (f.c == nullptr || f.param != timer_)
      throw std::runtime_error("simavr: TIFR0's write handler is not Timer0's");
    f.c = on_tifr_write;
    f.param = this;
  }
  Timer0AsOnTheChip(const Timer0AsOnTheChip&) = delete;  // simavr holds a pointer to it
  Timer0AsOnTheChip& operator=(const Timer0AsOnTheChip&) = delete;

 private:
  /// Writing 1 clears that flag (TOV0 bit 0, OCF0A bit 1, OCF0B bit 2), nothing else.
  static void on_tifr_write(avr_t* avr, avr_io_addr_t, uint8_t v, void* p) {
    avr_timer_t* t = static_cast<Timer0AsOnTheChip*>(p)->timer_;
    avr_int_vector_t* flags[3] = {&t->overflow, &t->comp[AVR_TIMER_COMPA].interrupt,
                                  &t->comp[AVR_TIMER_COMPB].interrupt};
    for (avr_int_vector_t* f : flags)
      if ((v & (1u << f->raised.bit)) != 0 && avr_regbit_get(avr, f->raised))
        avr_clear_interrupt(avr, f);
  }
  static void on_write(avr_t* avr, avr_io_addr_t addr, uint8_t v, void* p) {
    auto* self = static_cast<Timer0AsOnTheChip*>(p);
    avr->data[addr] = v;
    self->timer_->comp[AVR_TIMER_COMPB].comp_cycles = 0;  // simavr's own compare B stays off
    avr_cycle_timer_cancel(avr, fire, self);
    const avr_cycle_count_t period = self->timer_->tov_cycles;
    if (period == 0) return;
    avr_cycle_count_t when = self->timer_->tov_base + v * period / kTop;
    while (when <= avr->cycle) when += period;
    avr_cycle_timer_register(avr, when - avr->cycle, fire, self);
  }
  static avr_cycle_count_t fire(avr_t* avr, avr_cycle_count_t when, void* p) {
    auto* self = static_cast<Timer0AsOnTheChip*>(p);
    avr_raise_interrupt(avr, &self->timer_->comp[AVR_TIMER_COMPB].interrupt);
    return when + self->timer_->tov_cycles;  // again each period until OCR0B changes
  }

  avr_timer_t* timer_ = nullptr;
};

}  // namespace mecanum::sim
