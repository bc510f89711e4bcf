#pragma once
// Hardware on the pins of the simulated ATmega328P (the AVR runner,
// avr_firmware.hpp, and the firmware tests' harness attach it alike): a
// device hears changes of the output pins it watches and drives input pins at
// times of its choosing.

#include <limits>
#include <vector>

namespace mecanum::sim {

/// An I/O pin of the ATmega328P: port 'B', 'C' or 'D' and bit 0..7 (Arduino D6 = {'D', 6}).
struct AvrPin {
  char port;
  int bit;
};

/// What a device may do to the AVR: set the level of an input pin now.
class AvrPinDriver {
 public:
  virtual void drive(AvrPin pin, bool level) = 0;

 protected:
  ~AvrPinDriver() = default;
};

/// A device on the AVR's pins, advanced with it.
class AvrPinDevice {
 public:
  virtual ~AvrPinDevice() = default;
  /// The output pins whose changes it wants to hear about.
  [[nodiscard]] virtual std::vector<AvrPin> watched() const = 0;
  /// A watched pin changed (or was written again: a device keeps the level it
  /// last saw) at simulated time t (s).
  virtual void on_pin(AvrPin pin, bool level, double t, AvrPinDriver& driver) = 0;
  /// When it next wants to act (s); infinity: not before a pin change.
  [[nodiscard]] virtual double next_event() const {
    return std::numeric_limits<double>::infinity();
  }
  /// Called at next_event() (within one instruction).
  virtual void on_event(double /*t*/, AvrPinDriver& /*driver*/) {}
};

}  // namespace mecanum::sim
