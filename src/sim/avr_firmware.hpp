#pragma once
// Processor in the loop: the real firmware ELF in a simulated ATmega328P
// (libsimavr) as the vehicle's controller. Simulated AVR cycles are simulated
// time (16 MHz, cycle 0 = t 0). Its UART carries exactly the bytes the AVR
// reads and writes, at simavr's character time for the baud the firmware set;
// the motor commands are what the motor driver would see (the timer compare
// registers and the DIR pins); the wheel model's rotation arrives as
// quadrature edges on the encoder pins at the times the wheel passes each
// count, so the firmware's pin-change interrupts count them. The MCU starts
// as after power-on (PORF in MCUSR) with an erased EEPROM.
//
// More hardware on the AVR's pins: an AvrPinDevice (avr_pins.hpp) watches
// output pins and drives input pins at times of its choosing; run_until stops
// at its events. The sonar bus (software UART on D6, RS485 direction on D13)
// is one: set_sonar_echo attaches it.

#include <memory>
#include <string>

#include "sim/avr_pins.hpp"
#include "sim/vehicle_firmware.hpp"

namespace mecanum::sim {

class AvrFirmware final : public VehicleFirmware {
 public:
  static constexpr double kHz = 16e6;
  /// Loads the ELF (checked by check_avr_elf first); throws std::runtime_error
  /// with the reason when simavr cannot run it.
  static std::unique_ptr<AvrFirmware> load(const std::string& elf_path);
  ~AvrFirmware() override;
  AvrFirmware(const AvrFirmware&) = delete;
  AvrFirmware& operator=(const AvrFirmware&) = delete;

  void receive(uint8_t byte) override;
  std::string take_output() override;
  void run_until(double t, const double counts[4]) override;
  void pwm(int16_t duty[4]) const override;
  [[nodiscard]] std::optional<mecanum_fw::State> state() const override { return std::nullopt; }
  [[nodiscard]] std::string describe() const override;
  /// The sonar bus on D6/D13 (sonar_pin_bus), attached at the first call:
  /// its sensors hear what `echo` says.
  void set_sonar_echo(SonarEcho echo) override;

  /// Adds a device on the pins (it must outlive this runner).
  void attach(AvrPinDevice& device);
  /// Resets after a crash of the simulated MCU (the firmware then boots latched).
  [[nodiscard]] int crashes() const;
  /// Simulated time of the AVR, s.
  [[nodiscard]] double time() const;

 private:
  struct Impl;
  explicit AvrFirmware(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace mecanum::sim
