#pragma once
// simavr harness: the real firmware ELF in a simulated ATmega328P at 16 MHz,
// its UART wired to byte queues (honouring simavr's XON/XOFF), its PWM read
// from the timer registers (simavr does not toggle pins in phase-correct PWM),
// and a motor/encoder model that turns PWM into quadrature edges, so the
// firmware's own PI loop closes.

extern "C" {
#include <avr_eeprom.h>
#include <avr_ioport.h>
#include <avr_timer.h>
#include <avr_uart.h>
#include <sim_avr.h>
#include <sim_cycle_timers.h>
#include <sim_elf.h>
}

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/avr_pins.hpp"

namespace avrsim {

class Firmware {
 public:
  static constexpr double kHz = 16e6;

  explicit Firmware(const char* elf_path) {
    std::memset(&fw_, 0, sizeof fw_);
    if (elf_read_firmware(elf_path, &fw_) != 0)
      throw std::runtime_error(std::string("cannot read ") + elf_path);
    avr_ = avr_make_mcu_by_name("atmega328p");
    if (!avr_) throw std::runtime_error("simavr has no atmega328p");
    avr_init(avr_);
    avr_->frequency = static_cast<uint32_t>(kHz);
    avr_load_firmware(avr_, &fw_);
    uint32_t flags = 0;
    avr_ioctl(avr_, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~AVR_UART_FLAG_STDIO;  // replies go to our queue, not the console
    avr_ioctl(avr_, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    avr_irq_register_notify(avr_io_getirq(avr_, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                            on_output, this);
    avr_irq_register_notify(avr_io_getirq(avr_, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON),
                            on_xon, this);
    avr_irq_register_notify(avr_io_getirq(avr_, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF),
                            on_xoff, this);
    uart_in_ = avr_io_getirq(avr_, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    avr_register_io_write(avr_, kEecr, on_eecr_write, this);
    set_power_on_flag();
  }
  ~Firmware() { avr_terminate(avr_); }
  Firmware(const Firmware&) = delete;
  Firmware& operator=(const Firmware&) = delete;

  static constexpr uint16_t kMcusr = 0x54, kEecr = 0x3F;
  /// One character on simavr's wire at the firmware's 57143 baud: simavr 1.6
  /// always counts a parity bit, 11 bits = 192.5 us (the real 8N1 link: 175 us).
  static constexpr double kByteUs = 11.0 / 57142.857 * 1e6;

  /// Power-on as the hardware does it: simavr clears MCUSR at reset, a real
  /// ATmega328P sets PORF after power-up.
  void set_power_on_flag() { avr_->data[kMcusr] |= 0x01; }
  /// Power cycle: reset with PORF (avr_reset alone looks like a reset of unknown cause).
  void power_cycle() {
    avr_reset(avr_);
    set_power_on_flag();
  }

  /// Wire timing: 0 = bytes go in as fast as simavr's 64-byte input FIFO takes
  /// them (a sender with a deep buffer); > 0 = one byte per this many us (a
  /// byte's arrival time is then when it was fed, +1 character time in simavr).
  double pace_us = 0;
  /// Cycle at which each byte was handed to the UART, in order (cleared by clear_fed()).
  const std::vector<avr_cycle_count_t>& fed() const { return fed_; }
  void clear_fed() { fed_.clear(); }
  std::size_t pending_input() const { return rx_.size(); }

  /// Real EEPROM timing: simavr completes a write at once; the hardware keeps
  /// EEPE set for 3.4 ms, and a firmware that waits for it stalls that long.
  /// Writes to EECR while busy are counted (must not happen).
  double eeprom_write_us = 0;
  int eeprom_writes = 0, eeprom_busy_violations = 0;

  /// Cycles at which the program counter reached `probe_pc` (byte address).
  uint32_t probe_pc = 0xFFFFFFFF;
  std::vector<avr_cycle_count_t> probe_hits;

  /// A hung main loop: every `wdr` instruction becomes `nop`, so the hardware
  /// watchdog fires; restore_watchdog_kick() puts them back.
  void disable_watchdog_kick() {
    for (uint32_t a = 0; a + 1 < fw_.flashsize; a += 2)
      if (word_at(a) == 0x95A8) {
        avr_->flash[a] = avr_->flash[a + 1] = 0;
        wdr_at_.push_back(a);
      }
  }
  void restore_watchdog_kick() {
    for (uint32_t a : wdr_at_) avr_->flash[a] = 0xA8, avr_->flash[a + 1] = 0x95;
    wdr_at_.clear();
  }

  avr_t* avr() { return avr_; }
  const elf_firmware_t& elf() const { return fw_; }
  double time_ms() const { return static_cast<double>(avr_->cycle) / kHz * 1e3; }
  uint8_t reg(uint16_t addr) const { return avr_->data[addr]; }

  void send(const std::string& s) { rx_.insert(rx_.end(), s.begin(), s.end()); }
  std::string take_output() {
    std::string t;
    t.swap(out_);
    return t;
  }
  const std::string& output() const { return out_; }

  /// Signed PWM duty per channel from OCR registers and direction pins.
  void pwm(int duty[4]) const {
    const uint8_t portb = reg(0x25), portd = reg(0x2B);
    const uint8_t ocr2b = reg(0xB4), ocr2a = reg(0xB3), ocr1a = reg(0x88), ocr1b = reg(0x8A);
    duty[0] = (portd & (1 << 2)) ? ocr2b : -ocr2b;
    duty[1] = (portb & (1 << 4)) ? ocr2a : -ocr2a;
    duty[2] = (portb & (1 << 0)) ? ocr1a : -ocr1a;
    duty[3] = (portd & (1 << 7)) ? ocr1b : -ocr1b;
  }

  /// Motor model on/off: wheels follow PWM with a first-order lag and produce
  /// quadrature edges on the encoder pins (PWM 255 = 654 mm/s).
  bool motors = false;
  double counts_per_mm = 3072.0 / (3.14159265358979 * 100.0), tau_s = 0.05, max_speed = 654.0;
  double wheel_speed[4] = {0, 0, 0, 0};

  /// Runs for `ms` of simulated time, feeding UART bytes and encoder edges.
  void run_ms(double ms) {
    const avr_cycle_count_t end = avr_->cycle + static_cast<avr_cycle_count_t>(ms * kHz / 1e3);
    while (avr_->cycle < end) step_block(end);
  }

  /// Executes single instructions until pc == target (byte address) or the limit.
  bool run_until_pc(uint32_t target, avr_cycle_count_t limit) {
    const avr_cycle_count_t end = avr_->cycle + limit;
    while (avr_->cycle < end) {
      if (avr_->pc == target) return true;
      feed_uart();
      if (avr_run(avr_) == cpu_Crashed) throw std::runtime_error("firmware crashed");
    }
    return false;
  }

  /// Sets encoder pins directly (port 'C' or 'D', bit) for ISR measurements.
  /// The pin is then driven from outside: simavr re-raises an input pin with
  /// its pull-up on to 1 at every write of its PORT register unless the pin is
  /// declared external (with its level), so an encoder or bus pin the firmware
  /// pulls up would read 1 again whenever the firmware writes another bit of
  /// the port (the soft UART writes PORTD every bit).
  void set_pin(char port, int bit, int level) {
    const int k = port - 'A';
    external_mask_[k] = static_cast<uint8_t>(external_mask_[k] | (1u << bit));
    external_value_[k] = static_cast<uint8_t>(level ? external_value_[k] | (1u << bit)
                                                    : external_value_[k] & ~(1u << bit));
    avr_ioport_external_t ext{};
    ext.name = static_cast<unsigned long>(port);
    ext.mask = external_mask_[k];
    ext.value = external_value_[k];
    avr_ioctl(avr_, AVR_IOCTL_IOPORT_SET_EXTERNAL(port), &ext);
    avr_raise_irq(avr_io_getirq(avr_, AVR_IOCTL_IOPORT_GETIRQ(port), bit), level);
  }

  /// A device on the pins (src/sim/avr_pins.hpp: the sonar bus) as the AVR runner attaches
  /// it: it hears its watched pins change and acts at its next_event (a cycle timer). Attach
  /// after simavr's power-on reset (the first instructions: it clears the cycle timers).
  void attach(mecanum::sim::AvrPinDevice& device) {
    device_ = &device;
    for (const mecanum::sim::AvrPin& pin : device.watched()) {
      watched_.push_back({this, pin});
      avr_irq_register_notify(avr_io_getirq(avr_, AVR_IOCTL_IOPORT_GETIRQ(pin.port), pin.bit),
                              on_device_pin, &watched_.back());
    }
    schedule_device();
  }

  uint16_t word_at(uint32_t byte_addr) const {
    return static_cast<uint16_t>(avr_->flash[byte_addr] | (avr_->flash[byte_addr + 1] << 8));
  }

  /// Byte address of the first symbol whose (mangled) name contains `part`
  /// (`exact`: whose name is `part`).
  uint32_t symbol(const char* part, bool exact = false) const {
    for (uint32_t i = 0; i < fw_.symbolcount; ++i) {
      const char* name = fw_.symbol[i]->symbol;
      if (exact ? std::strcmp(name, part) == 0 : std::strstr(name, part) != nullptr)
        return fw_.symbol[i]->addr;
    }
    throw std::runtime_error(std::string("no symbol ") + part);
  }

 private:
  struct PinDriver final : mecanum::sim::AvrPinDriver {
    Firmware* f;
    explicit PinDriver(Firmware* fw) : f(fw) {}
    void drive(mecanum::sim::AvrPin pin, bool level) override {
      f->set_pin(pin.port, pin.bit, level ? 1 : 0);
    }
  };
  struct Watched {
    Firmware* f;
    mecanum::sim::AvrPin pin;
  };
  static void on_device_pin(avr_irq_t*, uint32_t value, void* p) {
    auto* w = static_cast<Watched*>(p);
    w->f->device_->on_pin(w->pin, value != 0, w->f->time_ms() * 1e-3, w->f->driver_);
    w->f->schedule_device();
  }
  static avr_cycle_count_t on_device_event(avr_t*, avr_cycle_count_t, void* p) {
    auto* f = static_cast<Firmware*>(p);
    f->device_->on_event(f->time_ms() * 1e-3, f->driver_);
    f->schedule_device();
    return 0;
  }
  void schedule_device() {
    avr_cycle_timer_cancel(avr_, on_device_event, this);
    const double e = device_->next_event();
    if (!std::isfinite(e)) return;
    const auto at = static_cast<avr_cycle_count_t>(std::ceil(std::max(0.0, e * kHz)));
    avr_cycle_timer_register(avr_, at > avr_->cycle ? at - avr_->cycle : 1, on_device_event, this);
  }

  static void on_output(avr_irq_t*, uint32_t value, void* p) {
    static_cast<Firmware*>(p)->out_ += static_cast<char>(value);
  }
  static void on_xon(avr_irq_t*, uint32_t, void* p) { static_cast<Firmware*>(p)->xon_ = true; }
  static void on_xoff(avr_irq_t*, uint32_t, void* p) { static_cast<Firmware*>(p)->xon_ = false; }
  // Runs after simavr's own EECR handler (which performs the write at once).
  static void on_eecr_write(avr_t* avr, avr_io_addr_t addr, uint8_t v, void* p) {
    auto* f = static_cast<Firmware*>(p);
    if (f->eeprom_write_us <= 0) return;
    if (f->eeprom_busy_until_ != 0) {
      ++f->eeprom_busy_violations;
      avr->data[addr] |= 0x02;
      return;
    }
    if (v & 0x02) {  // EEPE: a write starts
      ++f->eeprom_writes;
      f->eeprom_busy_until_ =
          avr->cycle + static_cast<avr_cycle_count_t>(f->eeprom_write_us * kHz / 1e6);
      avr->data[addr] |= 0x02;
    }
  }

  void feed_uart() {
    if (eeprom_busy_until_ != 0 && avr_->cycle >= eeprom_busy_until_) {
      avr_->data[kEecr] &= static_cast<uint8_t>(~0x02);
      eeprom_busy_until_ = 0;
    }
    if (avr_->pc == probe_pc) probe_hits.push_back(avr_->cycle);
    if (!xon_ || rx_.empty()) return;
    if (pace_us > 0) {
      if (avr_->cycle < next_feed_) return;
      next_feed_ = avr_->cycle + static_cast<avr_cycle_count_t>(pace_us * kHz / 1e6);
    }
    const uint8_t c = rx_.front();
    rx_.pop_front();
    fed_.push_back(avr_->cycle);
    avr_raise_irq(uart_in_, c);
  }

  // Runs about 0.1 ms, then updates the motor model and the encoder pins.
  void step_block(avr_cycle_count_t end) {
    const avr_cycle_count_t start = avr_->cycle;
    const avr_cycle_count_t block = std::min<avr_cycle_count_t>(end, avr_->cycle + 1600);
    while (avr_->cycle < block) {
      feed_uart();
      if (avr_run(avr_) == cpu_Crashed) throw std::runtime_error("firmware crashed");
    }
    if (!motors) return;
    int duty[4];
    pwm(duty);
    const double dt = static_cast<double>(avr_->cycle - start) / kHz;
    static const char port[4] = {'D', 'C', 'C', 'C'};
    static const int bit_a[4] = {4, 0, 2, 4};
    for (int i = 0; i < 4; ++i) {
      wheel_speed[i] +=
          (duty[i] / 255.0 * max_speed - wheel_speed[i]) * (1 - std::exp(-dt / tau_s));
      position_[i] += wheel_speed[i] * dt * counts_per_mm;
      const long q = static_cast<long>(std::floor(position_[i]));
      // Gray code of the count: 00 01 11 10 (A = bit 0, B = bit 1).
      static const int a_of[4] = {0, 1, 1, 0}, b_of[4] = {0, 0, 1, 1};
      const int phase = static_cast<int>(((q % 4) + 4) % 4);
      if (phase != phase_[i]) {
        set_pin(port[i], bit_a[i], a_of[phase]);
        set_pin(port[i], bit_a[i] + 1, b_of[phase]);
        phase_[i] = phase;
      }
    }
  }

  elf_firmware_t fw_;
  avr_t* avr_ = nullptr;
  avr_irq_t* uart_in_ = nullptr;
  std::deque<uint8_t> rx_;
  std::string out_;
  bool xon_ = false;
  avr_cycle_count_t next_feed_ = 0, eeprom_busy_until_ = 0;
  std::vector<avr_cycle_count_t> fed_;
  std::vector<uint32_t> wdr_at_;
  double position_[4] = {0, 0, 0, 0};
  int phase_[4] = {0, 0, 0, 0};
  uint8_t external_mask_[8] = {}, external_value_[8] = {};  // ports A..H, set_pin()
  mecanum::sim::AvrPinDevice* device_ = nullptr;
  PinDriver driver_{this};
  std::deque<Watched> watched_;  // stable addresses: simavr keeps pointers to them
};

}  // namespace avrsim
