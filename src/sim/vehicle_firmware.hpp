#pragma once
// The controller inside the simulated vehicle, as the wheel model sees it:
// bytes in and out at its UART, encoder positions in, signed PWM duty out.
// Two implementations: the firmware's portable core compiled for the host
// (the default: fast and bit-for-bit repeatable) and the real AVR binary in
// simavr (processor in the loop, src/sim/avr_firmware.hpp).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "core/result.hpp"
#include "sim/sonar_bus_model.hpp"
#include "vehicle_core.h"

namespace mecanum::sim {

class VehicleFirmware {
 public:
  virtual ~VehicleFirmware() = default;
  /// A byte arriving at the UART at the firmware's current time.
  virtual void receive(uint8_t byte) = 0;
  /// Bytes the firmware has sent since the last call.
  virtual std::string take_output() = 0;
  /// Runs the firmware from its current time to `t` (s, increasing) while each
  /// encoder moves linearly from where it was at the previous call to
  /// `counts[i]` (fractional counts, channel sense).
  virtual void run_until(double t, const double counts[4]) = 0;
  /// Signed PWM duty per channel, -255..255, as the motor driver sees it now.
  virtual void pwm(int16_t duty[4]) const = 0;
  /// The firmware's state where it can be seen without the protocol (the host
  /// core); nullopt for the AVR binary (its state lives in its RAM).
  [[nodiscard]] virtual std::optional<mecanum_fw::State> state() const = 0;
  /// The host-compiled core, or null.
  [[nodiscard]] virtual const mecanum_fw::VehicleCore* host_core() const { return nullptr; }
  /// For people: which firmware this is.
  [[nodiscard]] virtual std::string describe() const = 0;
  /// The sensors on the firmware's sonar bus hear what `echo` says. A firmware
  /// without a bus emulation ignores it: its sensors all read dead.
  virtual void set_sonar_echo(SonarEcho echo) = 0;
};

/// The portable core as the AVR's main loop runs it: ticks every 10 ms with the
/// whole encoder counts, replies written at once (its sink has unbounded room).
class HostCoreFirmware final : public VehicleFirmware {
 public:
  explicit HostCoreFirmware(const mecanum_fw::Settings& settings);
  HostCoreFirmware(const HostCoreFirmware&) = delete;  // the sonar wire points into it
  HostCoreFirmware& operator=(const HostCoreFirmware&) = delete;
  void receive(uint8_t byte) override;
  std::string take_output() override;
  void run_until(double t, const double counts[4]) override;
  void pwm(int16_t duty[4]) const override;
  [[nodiscard]] std::optional<mecanum_fw::State> state() const override { return core_.state(); }
  [[nodiscard]] const mecanum_fw::VehicleCore* host_core() const override { return &core_; }
  [[nodiscard]] std::string describe() const override { return "host-compiled firmware core"; }
  void set_sonar_echo(SonarEcho echo) override { sonar_bus_.set_echo(std::move(echo)); }

 private:
  struct Sink final : mecanum_fw::Sink {
    std::string text;
    void write(const char* s) override { text += s; }
  };
  /// The firmware's sonar port, wired to the simulated bus at the core's time.
  struct SonarWire final : mecanum_fw::SonarPort {
    SonarBusModel* bus = nullptr;
    double t = 0.0;
    bool send(const uint8_t* bytes, uint8_t n) override { return bus->master_send(bytes, n, t); }
    bool read(uint8_t& byte) override { return bus->master_read(byte, t); }
  };
  mecanum_fw::VehicleCore core_;
  Sink out_;
  SonarBusModel sonar_bus_;
  SonarWire sonar_wire_;
  uint32_t now_ms_ = 0, next_tick_ms_ = mecanum_fw::kTickMs;
  int16_t pwm_[4] = {0, 0, 0, 0};
};

/// The settings both firmwares start with: the firmware's defaults with the
/// vehicle's encoder resolution.
mecanum_fw::Settings vehicle_settings(double counts_per_rev);

/// Checks that `path` can be the vehicle's AVR firmware before anything loads
/// it: a regular file of at most 4 MB, ELF magic, machine AVR; and that this
/// build has the AVR runner. The error says what is wrong.
Result<bool> check_avr_elf(const std::string& path);

/// The firmware for a vehicle: the host core when `elf_path` is empty, else the
/// AVR binary in simavr (throws std::runtime_error with check_avr_elf's reason).
std::unique_ptr<VehicleFirmware> make_vehicle_firmware(const std::string& elf_path,
                                                       double counts_per_rev);

}  // namespace mecanum::sim
