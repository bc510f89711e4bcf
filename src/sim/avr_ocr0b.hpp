#pragma once
// Timer0's compare unit B as on the chip, for simavr 1.6 (used by the AVR
// runner and the firmware tests' harness; needs the simavr headers).
//
// simavr restarts a CTC timer's period whenever an OCR register is written
// (avr_timer_write_ocr reconfigures the timer); the chip does not: its compare
// unit B simply matches when TCNT0 next equals OCR0B. The firmware's software
// UART (the sonar bus) rewrites OCR0B every bit, so this takes over OCR0B's
// writes and raises TIMER0_COMPB as the chip would (Timer0: CTC, 250 counts).

extern "C" {
#include <avr_timer.h>
#include <sim_avr.h>
#include <sim_cycle_timers.h>
}

#include <stdexcept>

namespace mecanum::sim {

class Ocr0bAsOnTheChip {
 public:
  static constexpr avr_io_addr_t kOcr0b = 0x48;
  static constexpr unsigned kTop = 250;  ///< Timer0's period in counts (firmware/avr/clock.cpp)

  explicit Ocr0bAsOnTheChip(avr_t* avr) {
    auto& w = avr->io[AVR_DATA_TO_IO(kOcr0b)].w;
    // simavr registers an OCR's write handler with its comparator (not the
    // timer) as the parameter; the timer is the comparator's parent.
    auto* comp = static_cast<avr_timer_comp_t*>(w.param);
    if (comp == nullptr || comp->r_ocr != kOcr0b || &comp->timer->comp[AVR_TIMER_COMPB] != comp)
      throw std::runtime_error("simavr: OCR0B's write handler is not Timer0's comparator B");
    timer_ = comp->timer;
    w.c = on_write;
    w.param = this;
  }
  Ocr0bAsOnTheChip(const Ocr0bAsOnTheChip&) = delete;  // simavr holds a pointer to it
  Ocr0bAsOnTheChip& operator=(const Ocr0bAsOnTheChip&) = delete;

 private:
  static void on_write(avr_t* avr, avr_io_addr_t addr, uint8_t v, void* p) {
    auto* self = static_cast<Ocr0bAsOnTheChip*>(p);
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
    auto* self = static_cast<Ocr0bAsOnTheChip*>(p);
    avr_raise_interrupt(avr, &self->timer_->comp[AVR_TIMER_COMPB].interrupt);
    return when + self->timer_->tov_cycles;  // again each period until OCR0B changes
  }

  avr_timer_t* timer_ = nullptr;
};

}  // namespace mecanum::sim
