#pragma once
// The slave side of the kit's sonar bus (RS485, 19200 baud 8N1) in the
// simulator: four "Dual UltraSonic" sensors at 0x11..0x14 that decode the
// master's frames byte by byte with the firmware's own decoder
// (firmware/core/sonar_protocol.h) and answer as the kit's sensors do:
//   trigger -> the echo is measured now (SonarEcho at the time the trigger
//              frame has arrived), ready kSonarMeasureMs later; no answer
//   getDist -> after the processing latency, but never before the measurement
//              is ready, the distance frame (whole cm, 0xFFFF = no echo)
// Every byte takes its time on the wire (10 bit times), both ways; the bus is
// half duplex and the master does not talk over an answer (the firmware's
// driver waits for it), so collisions are not modelled.

#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <utility>

#include "sonar_protocol.h"

namespace mecanum::sim {

/// What the sonar with bus address `address` hears when it pings at simulated time t (s): the
/// range in mm of the nearest echo in its cone, or nullopt (no echo). Set by the world.
/// A NaN range means the sensor is broken at t: it answers nothing (the firmware reports it dead).
using SonarEcho = std::function<std::optional<double>(std::uint8_t address, double t)>;
/// Hears every frame the sensors decode, at the time its last byte has arrived (for tests).
using SonarFrameListener = std::function<void(const mecanum_fw::SonarFrame& frame, double t)>;

struct SonarBusConfig {
  double baud = mecanum_fw::kSonarBaud;
  double measure_s = mecanum_fw::kSonarMeasureMs * 1e-3;  ///< trigger -> reading ready
  double reply_latency_s = 0.001;  ///< a sensor's processing time before it answers getDist
};

class SonarBusModel {
 public:
  explicit SonarBusModel(const SonarBusConfig& cfg = {});

  /// Unset (the default): no sensor answers.
  void set_echo(SonarEcho echo) { echo_ = std::move(echo); }
  /// The master starts sending a frame at time t; false (nothing sent) while
  /// its previous frame is still on the wire.
  bool master_send(const std::uint8_t* bytes, std::size_t n, double t);
  /// The next byte that has fully arrived at the master by time t.
  bool master_read(std::uint8_t& byte, double t);
  /// Lets the sensors hear everything on the wire up to time t.
  void advance(double t);

  /// The bit-level front end (sonar_pin_bus): a byte the master sent has fully
  /// arrived at the sensors at time t (not after bytes already handed in).
  void sensors_hear(std::uint8_t byte, double t);
  /// The next byte the sensors put on the wire and the time its start bit
  /// begins, in order; false when no answer is waiting.
  bool take_answer(std::uint8_t& byte, double& start);
  void set_listener(SonarFrameListener listener) { listener_ = std::move(listener); }

  /// Seconds one byte takes on the wire.
  [[nodiscard]] double byte_time() const { return 10.0 / cfg_.baud; }

 private:
  struct Sensor {
    bool measured = false;  ///< a trigger was heard (the buffer holds a reading)
    bool broken = false;    ///< the echo callback said NaN at the last trigger
    double ready_t = 0.0;   ///< when that reading is ready
    std::uint16_t cm = mecanum_fw::kSonarNoEcho;
  };
  void on_frame(const mecanum_fw::SonarFrame& f, double t);
  void answer(std::uint8_t address, std::uint16_t cm, double start);

  SonarBusConfig cfg_;
  SonarEcho echo_;
  SonarFrameListener listener_;
  mecanum_fw::SonarDecoder decoder_{};
  Sensor sensors_[mecanum_fw::kSonarCount];
  std::deque<std::pair<double, std::uint8_t>> to_sensors_, to_master_;  ///< (arrival time, byte)
  double master_free_t_ = 0.0;  ///< the master's last byte has left by then
  double bus_free_t_ = 0.0;     ///< the sensors' last answer byte has left by then
};

}  // namespace mecanum::sim
