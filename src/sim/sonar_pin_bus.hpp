#pragma once
// The kit's sonar bus at the AVR's pins: the RS485 transceiver on D6 (data)
// and D13 (DE and /RE: high = the AVR drives the bus), and the four sensors
// behind it (sonar_bus_model, the same sensors the host-compiled firmware
// core talks to). While D13 is high, the firmware's D6 levels are decoded as
// 8N1 at the sensors' 19200 baud (each bit sampled in its middle, as a UART
// does: the firmware's bit clock, 19231 baud, is 0.16 % off, as on the
// robot); the sensors' answers are driven onto D6 bit by bit while D13 is low.
// Event driven: it hears pin changes and asks to be woken at bit times, so it
// costs a few calls per bit, not a sample every few cycles.

#include <cstdint>
#include <deque>
#include <optional>
#include <utility>
#include <vector>

#include "sim/avr_pins.hpp"
#include "sim/sonar_bus_model.hpp"

namespace mecanum::sim {

class SonarPinBus final : public AvrPinDevice {
 public:
  static constexpr AvrPin kData{'D', 6}, kDirection{'B', 5};

  explicit SonarPinBus(const SonarBusConfig& cfg = {});

  /// What the sensors hear (unset: no sensor answers, the firmware reads them dead).
  void set_echo(SonarEcho echo) { bus_.set_echo(std::move(echo)); }
  void set_listener(SonarFrameListener listener) { bus_.set_listener(std::move(listener)); }
  /// Bytes from the AVR without a stop bit (a slipping bit clock shows here).
  [[nodiscard]] int framing_errors() const { return framing_errors_; }
  /// Bytes decoded from the AVR's D6.
  [[nodiscard]] long bytes_heard() const { return bytes_heard_; }

  [[nodiscard]] std::vector<AvrPin> watched() const override { return {kData, kDirection}; }
  void on_pin(AvrPin pin, bool level, double t, AvrPinDriver& driver) override;
  [[nodiscard]] double next_event() const override;
  void on_event(double t, AvrPinDriver& driver) override;

 private:
  /// D6's level at time s while the byte starting at *start_ is received.
  [[nodiscard]] bool level_at(double s) const;
  void decode_byte();

  SonarBusModel bus_;
  double bit_;                                  ///< s per bit at the sensors' baud
  bool idle_driven_ = false;                    ///< the idle (high) level has been put on D6
  bool avr_drives_ = false;                     ///< D13 high
  bool line_ = true;                            ///< D6 as the AVR drives it
  std::optional<double> start_;                 ///< falling edge of the start bit being received
  std::vector<std::pair<double, bool>> edges_;  ///< D6 changes since *start_
  std::deque<std::pair<double, bool>> drive_;   ///< the sensors' bit levels to come
  double drive_until_ = 0;                      ///< their last stop bit ends then
  int framing_errors_ = 0;
  long bytes_heard_ = 0;
};

}  // namespace mecanum::sim
