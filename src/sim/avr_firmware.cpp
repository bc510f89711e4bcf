#include "sim/avr_firmware.hpp"

extern "C" {
#include <avr_extint.h>
#include <avr_ioport.h>
#include <avr_uart.h>
#include <sim_avr.h>
#include <sim_elf.h>
}

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <stdexcept>

#include <fmt/format.h>

#include "sim/avr_timer0.hpp"
#include "sim/sonar_pin_bus.hpp"

namespace mecanum::sim {
namespace {

// ATmega328P data-space addresses of what the motor driver sees.
constexpr uint16_t kPortB = 0x25, kPortD = 0x2B, kMcusr = 0x54;
constexpr uint16_t kOcr1aL = 0x88, kOcr1bL = 0x8A, kOcr2a = 0xB3, kOcr2b = 0xB4;
constexpr uint8_t kPorf = 0x01;
constexpr uint32_t kFlashBytes = 32768, kEepromBytes = 1024;
constexpr avr_cycle_count_t kNever = ~avr_cycle_count_t{0};

/// The first cycle at or after the device's next event.
avr_cycle_count_t event_cycle(const AvrPinDevice& d) {
  const double e = d.next_event();
  if (!std::isfinite(e)) return kNever;
  return static_cast<avr_cycle_count_t>(std::ceil(std::max(0.0, e * AvrFirmware::kHz)));
}

/// Encoder A pins per channel (B is the next bit), firmware/avr/pins.h.
constexpr AvrPin kEncoderA[4] = {{'D', 4}, {'C', 0}, {'C', 2}, {'C', 4}};

/// simavr's messages: errors to stderr, the rest (e.g. "Loaded 15566 .text")
/// dropped, so that stdout stays the program's own (`demo` parses sim-world's).
void quiet_logger(avr_t*, const int level, const char* format, va_list ap) {
  if (level > LOG_ERROR) return;
  std::fputs("simavr: ", stderr);
  std::vfprintf(stderr, format, ap);
}

}  // namespace

struct AvrFirmware::Impl final : AvrPinDriver {
  std::string path;
  elf_firmware_t elf{};
  avr_t* avr = nullptr;
  avr_irq_t* uart_in = nullptr;
  bool xon = false;
  /// Bytes arrived at the pin while simavr's receive FIFO is full. simavr
  /// counts 11 bits a character, the link model 10: a host sending without
  /// pause gains on it, so the queue is bounded (beyond, bytes are lost, as a
  /// UART overrun loses them).
  std::deque<uint8_t> rx;
  static constexpr std::size_t kMaxRx = 1024;
  std::string out;
  /// Encoder positions (fractional counts) at the last run_until.
  double position[4] = {0, 0, 0, 0};
  long long count[4] = {0, 0, 0, 0};  ///< whole counts the pins show
  int crashes = 0;
  struct Device {
    AvrPinDevice* device;
    AvrPin pin;
    AvrFirmware::Impl* self;
  };
  std::vector<AvrPinDevice*> devices;
  std::deque<Device> watches;  ///< stable addresses: simavr keeps pointers to them
  /// A watched pin changed during the instructions being run: the devices'
  /// next events are looked at again before the next instruction.
  bool rescan = false;
  avr_cycle_count_t stop_at = 0;              ///< where the instructions being run stop
  std::unique_ptr<Timer0AsOnTheChip> timer0;  ///< the software UART's bit clock
  std::unique_ptr<SonarPinBus> sonar_bus;

  ~Impl() {
    if (avr) avr_terminate(avr);
    std::free(elf.flash);
    std::free(elf.eeprom);
    std::free(elf.fuse);
    std::free(elf.lockbits);
    for (uint32_t i = 0; i < elf.symbolcount; ++i) std::free(elf.symbol[i]);
    std::free(elf.symbol);
  }

  /// Per port ('B'..'D'): the pins driven from outside and their levels.
  uint8_t external_mask[3] = {0, 0, 0}, external_value[3] = {0, 0, 0};

  avr_irq_t* pin_irq(AvrPin p) const {
    return avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(p.port), p.bit);
  }
  void drive(AvrPin pin, bool level) override {
    if (pin.port < 'B' || pin.port > 'D' || pin.bit < 0 || pin.bit > 7)
      throw std::invalid_argument(fmt::format("no pin P{}{} on the ATmega328P", pin.port, pin.bit));
    // simavr sets an input pin whose PORT bit is 1 (pull-up on) to 1 on every
    // write to PORTx unless the pin is declared externally driven: without
    // this, each DIR write on PORTD would fake an edge on encoder 1 (PD4/PD5).
    const int k = pin.port - 'B';
    const auto bit = static_cast<uint8_t>(1u << pin.bit);
    external_mask[k] |= bit;
    external_value[k] =
        static_cast<uint8_t>(level ? external_value[k] | bit : external_value[k] & ~bit);
    avr_ioport_external_t e{};
    e.name = static_cast<unsigned char>(pin.port);
    e.mask = external_mask[k];
    e.value = external_value[k];
    avr_ioctl(avr, AVR_IOCTL_IOPORT_SET_EXTERNAL(pin.port), &e);
    avr_raise_irq(pin_irq(pin), level ? 1 : 0);
  }
  [[nodiscard]] double now() const { return static_cast<double>(avr->cycle) / kHz; }

  static void on_output(avr_irq_t*, uint32_t value, void* p) {
    static_cast<Impl*>(p)->out += static_cast<char>(value);
  }
  static void on_xon(avr_irq_t*, uint32_t, void* p) { static_cast<Impl*>(p)->xon = true; }
  static void on_xoff(avr_irq_t*, uint32_t, void* p) { static_cast<Impl*>(p)->xon = false; }
  static void on_watched(avr_irq_t*, uint32_t value, void* p) {
    auto* w = static_cast<Device*>(p);
    Impl& m = *w->self;
    w->device->on_pin(w->pin, value != 0, m.now(), m);
    if (event_cycle(*w->device) < m.stop_at) m.rescan = true;
  }

  /// Hands waiting bytes to simavr's UART while its FIFO takes them; simavr
  /// delivers them to the firmware one character time apart.
  void feed_uart() {
    while (xon && !rx.empty()) {
      const uint8_t c = rx.front();
      rx.pop_front();
      avr_raise_irq(uart_in, c);
    }
  }

  /// Puts the quadrature phase of channel i's whole count on its pins
  /// (Gray code 00 01 11 10 as B A: A leads B when the wheel turns forward).
  void show_count(int i) {
    static const int a_of[4] = {0, 1, 1, 0}, b_of[4] = {0, 0, 1, 1};
    const int phase = static_cast<int>(((count[i] % 4) + 4) % 4);
    const AvrPin a = kEncoderA[i], b{a.port, a.bit + 1};
    drive(a, a_of[phase] != 0);
    drive(b, b_of[phase] != 0);
  }

  void step_cpu() {
    const int st = avr_run(avr);
    if (st == cpu_Crashed || st == cpu_Done) {
      // A real MCU would be reset by its watchdog: reset without PORF, so the
      // firmware boots latched and says why.
      ++crashes;
      avr_reset(avr);
    }
  }

  void power_on() {
    avr->data[kMcusr] |= kPorf;  // simavr clears MCUSR at reset; the hardware sets PORF at power-up
    for (int i = 0; i < 4; ++i) show_count(i);
  }
};

std::unique_ptr<AvrFirmware> AvrFirmware::load(const std::string& elf_path) {
  avr_global_logger_set(quiet_logger);
  auto impl = std::make_unique<Impl>();
  impl->path = elf_path;
  if (elf_read_firmware(elf_path.c_str(), &impl->elf) != 0)
    throw std::runtime_error(fmt::format("{}: simavr cannot read this ELF file", elf_path));
  // simavr aborts the process on an image larger than the flash: refuse it here.
  if (impl->elf.flashsize == 0)
    throw std::runtime_error(fmt::format("{}: the ELF has no program (.text)", elf_path));
  if (impl->elf.flashbase + impl->elf.flashsize > kFlashBytes || impl->elf.eesize > kEepromBytes)
    throw std::runtime_error(fmt::format(
        "{}: {} bytes of program, {} of EEPROM: more than an ATmega328P holds ({} / {})", elf_path,
        impl->elf.flashsize, impl->elf.eesize, kFlashBytes, kEepromBytes));
  impl->avr = avr_make_mcu_by_name("atmega328p");
  if (!impl->avr) throw std::runtime_error("this simavr has no ATmega328P");
  avr_t* avr = impl->avr;
  avr_init(avr);
  avr->log = LOG_ERROR;
  avr->frequency = static_cast<uint32_t>(kHz);
  avr_load_firmware(avr, &impl->elf);
  avr->frequency = static_cast<uint32_t>(kHz);  // whatever the ELF's .mmcu section says
  uint32_t flags = 0;
  avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
  flags &= ~AVR_UART_FLAG_STDIO;  // replies go to the radio link, not to the console
  avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
  Impl* p = impl.get();
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                          Impl::on_output, p);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON),
                          Impl::on_xon, p);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF),
                          Impl::on_xoff, p);
  impl->uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
  // INT0/INT1 share PD2 (motor 1's DIR) and PD3 (its PWM). In the default ISC mode (low
  // level) simavr polls a low pin every cycle, interrupt enabled or not, with a new poll
  // for each write of PORTD while it is low: most of the runner's CPU whenever motor 1
  // turns backwards. The firmware enables neither (EIMSK = 0): a low level then only
  // sets the flag, as a falling edge does.
  avr_extint_set_strict_lvl_trig(avr, 0, 0);
  avr_extint_set_strict_lvl_trig(avr, 1, 0);
  impl->timer0 = std::make_unique<Timer0AsOnTheChip>(avr);
  impl->power_on();
  return std::unique_ptr<AvrFirmware>(new AvrFirmware(std::move(impl)));
}

AvrFirmware::AvrFirmware(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
AvrFirmware::~AvrFirmware() = default;

void AvrFirmware::receive(uint8_t byte) {
  if (impl_->rx.size() < Impl::kMaxRx) impl_->rx.push_back(byte);
  impl_->feed_uart();
}

std::string AvrFirmware::take_output() {
  std::string t;
  t.swap(impl_->out);
  return t;
}

void AvrFirmware::run_until(double t, const double counts[4]) {
  Impl& m = *impl_;
  avr_t* avr = m.avr;
  const auto end = static_cast<avr_cycle_count_t>(std::llround(t * kHz));
  if (end <= avr->cycle) return;
  const avr_cycle_count_t start = avr->cycle;
  const double span = static_cast<double>(end - start);
  // The cycle at which channel i's position, moving linearly from
  // position[i] to counts[i] over [start, end], reaches its next whole count.
  auto next_edge = [&](int i) -> avr_cycle_count_t {
    const double p0 = m.position[i], p1 = counts[i];
    const auto target = static_cast<long long>(std::floor(p1));
    if (target == m.count[i] || p1 == p0) return kNever;
    const double boundary =
        target > m.count[i] ? static_cast<double>(m.count[i] + 1) : static_cast<double>(m.count[i]);
    const double f = std::clamp((boundary - p0) / (p1 - p0), 0.0, 1.0);
    return start + static_cast<avr_cycle_count_t>(std::ceil(f * span));
  };
  avr_cycle_count_t edge[4];
  for (int i = 0; i < 4; ++i) edge[i] = next_edge(i);
  while (avr->cycle < end) {
    m.feed_uart();
    avr_cycle_count_t next = end;
    for (int i = 0; i < 4; ++i) next = std::min(next, edge[i]);
    for (AvrPinDevice* d : m.devices) next = std::min(next, event_cycle(*d));
    m.rescan = false;
    m.stop_at = next;
    // At least one instruction a pass: a device whose event stays due cannot stall the MCU.
    do m.step_cpu();
    while (avr->cycle < next && !m.rescan);
    for (int i = 0; i < 4; ++i) {
      if (edge[i] > avr->cycle) continue;
      m.count[i] += std::floor(counts[i]) > static_cast<double>(m.count[i]) ? 1 : -1;
      m.show_count(i);
      edge[i] = next_edge(i);
    }
    for (AvrPinDevice* d : m.devices)
      if (event_cycle(*d) <= avr->cycle) d->on_event(m.now(), m);
  }
  // Whatever the rounding of edge times: the pins show the wheel's count now.
  for (int i = 0; i < 4; ++i) {
    const auto target = static_cast<long long>(std::floor(counts[i]));
    while (m.count[i] != target) {
      m.count[i] += target > m.count[i] ? 1 : -1;
      m.show_count(i);
    }
    m.position[i] = counts[i];
  }
}

void AvrFirmware::pwm(int16_t duty[4]) const {
  const uint8_t* d = impl_->avr->data;
  const uint8_t portb = d[kPortB], portd = d[kPortD];
  // Magnitude from the compare registers (simavr does not toggle the pins in
  // phase-correct PWM), sign from the DIR pins (high = positive).
  const uint8_t mag[4] = {d[kOcr2b], d[kOcr2a], d[kOcr1aL], d[kOcr1bL]};
  const bool positive[4] = {(portd & (1 << 2)) != 0, (portb & (1 << 4)) != 0,
                            (portb & (1 << 0)) != 0, (portd & (1 << 7)) != 0};
  for (int i = 0; i < 4; ++i)
    duty[i] = static_cast<int16_t>(positive[i] ? mag[i] : -static_cast<int>(mag[i]));
}

std::string AvrFirmware::describe() const {
  return fmt::format("AVR firmware {} in simavr (ATmega328P, 16 MHz)", impl_->path);
}

void AvrFirmware::attach(AvrPinDevice& device) {
  impl_->devices.push_back(&device);
  for (const AvrPin& pin : device.watched()) {
    impl_->watches.push_back({&device, pin, impl_.get()});
    avr_irq_register_notify(impl_->pin_irq(pin), Impl::on_watched, &impl_->watches.back());
  }
}

void AvrFirmware::set_sonar_echo(SonarEcho echo) {
  if (!impl_->sonar_bus) {
    impl_->sonar_bus = std::make_unique<SonarPinBus>();
    attach(*impl_->sonar_bus);
  }
  impl_->sonar_bus->set_echo(std::move(echo));
}

int AvrFirmware::crashes() const {
  return impl_->crashes;
}

double AvrFirmware::time() const {
  return impl_->now();
}

}  // namespace mecanum::sim
