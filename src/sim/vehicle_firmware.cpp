#include "sim/vehicle_firmware.hpp"

#include <sys/stat.h>

#include <cmath>
#include <fstream>
#include <stdexcept>

#include <fmt/format.h>

#ifdef MECANUM_PIL
#include "sim/avr_firmware.hpp"
#endif

namespace mecanum::sim {

mecanum_fw::Settings vehicle_settings(double counts_per_rev) {
  mecanum_fw::Settings s;
  mecanum_fw::settings_defaults(s);
  s.counts_per_rev = static_cast<uint32_t>(std::lround(counts_per_rev));
  return s;
}

HostCoreFirmware::HostCoreFirmware(const mecanum_fw::Settings& settings) {
  core_.begin(settings, 0);
  sonar_wire_.bus = &sonar_bus_;  // both members: the object is never moved (held by unique_ptr)
}

void HostCoreFirmware::receive(uint8_t byte) {
  // As the AVR's main loop: no byte while the reply queue is full (the sink
  // here has unbounded room, so writing the queue out empties it).
  if (!core_.accepting()) {
    while (core_.poll(now_ms_, out_)) {
    }
  }
  core_.receive(static_cast<char>(byte), now_ms_);
}

std::string HostCoreFirmware::take_output() {
  std::string t;
  t.swap(out_.text);
  return t;
}

void HostCoreFirmware::run_until(double t, const double counts[4]) {
  now_ms_ = static_cast<uint32_t>(std::lround(t * 1e3));
  if (now_ms_ >= next_tick_ms_) {
    next_tick_ms_ += mecanum_fw::kTickMs;
    int32_t whole[4];
    for (int i = 0; i < 4; ++i) whole[i] = static_cast<int32_t>(std::floor(counts[i]));
    core_.tick(now_ms_, whole, pwm_);
  }
  // As the AVR main loop between ticks: the sonar bus is served, the newest
  // motion line takes effect once the link is quiet; replies (unbounded room
  // here) are written at once.
  sonar_wire_.t = t;
  core_.sonar().poll(now_ms_, sonar_wire_);
  while (core_.poll(now_ms_, out_)) {
  }
}

void HostCoreFirmware::pwm(int16_t duty[4]) const {
  for (int i = 0; i < 4; ++i) duty[i] = pwm_[i];
}

Result<bool> check_avr_elf(const std::string& path) {
  using R = Result<bool>;
  constexpr long long kMaxBytes = 4LL << 20;  // a 32 KB flash image with symbols is far below
  struct stat st {};
  if (path.empty()) return R::fail("no firmware file given");
  if (::stat(path.c_str(), &st) != 0) return R::fail(fmt::format("{}: no such file", path));
  if (!S_ISREG(st.st_mode)) return R::fail(fmt::format("{}: not a regular file", path));
  if (st.st_size > kMaxBytes)
    return R::fail(fmt::format("{}: {} bytes, more than an AVR firmware ELF can be ({} bytes)",
                               path, static_cast<long long>(st.st_size), kMaxBytes));
  std::ifstream in(path, std::ios::binary);
  unsigned char h[20] = {};
  if (!in.read(reinterpret_cast<char*>(h), sizeof h))
    return R::fail(fmt::format("{}: too short for an ELF file", path));
  if (h[0] != 0x7F || h[1] != 'E' || h[2] != 'L' || h[3] != 'F')
    return R::fail(fmt::format("{}: not an ELF file (build it with `make firmware`)", path));
  // e_ident[EI_CLASS] 1 = 32 bit, [EI_DATA] 1 = little endian: what avr-gcc writes.
  if (h[4] != 1 || h[5] != 1)
    return R::fail(fmt::format("{}: not a 32-bit little-endian ELF", path));
  constexpr unsigned kEmAvr = 83;
  const unsigned machine = h[18] | (h[19] << 8);
  if (machine != kEmAvr)
    return R::fail(fmt::format("{}: ELF for machine {}, not AVR ({})", path, machine, kEmAvr));
#ifndef MECANUM_PIL
  return R::fail("this build has no AVR runner (configure with -DMECANUM_PIL=ON and libsimavr)");
#else
  return R::ok(true);
#endif
}

std::unique_ptr<VehicleFirmware> make_vehicle_firmware(const std::string& elf_path,
                                                       double counts_per_rev) {
  const mecanum_fw::Settings settings = vehicle_settings(counts_per_rev);
  if (elf_path.empty()) return std::make_unique<HostCoreFirmware>(settings);
  if (auto ok = check_avr_elf(elf_path); !ok) throw std::runtime_error(ok.error());
#ifdef MECANUM_PIL
  // The AVR starts with its own defaults (erased EEPROM): the encoder model must match them.
  mecanum_fw::Settings defaults;
  mecanum_fw::settings_defaults(defaults);
  if (settings.counts_per_rev != defaults.counts_per_rev)
    throw std::runtime_error(fmt::format(
        "the AVR firmware starts with $3 = {} counts per revolution, the vehicle model has {}",
        defaults.counts_per_rev, settings.counts_per_rev));
  return AvrFirmware::load(elf_path);
#else
  return nullptr;  // not reached: check_avr_elf fails without the runner
#endif
}

}  // namespace mecanum::sim
