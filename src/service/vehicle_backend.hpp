#pragma once
// The hardware boundary as the service sees it: a clock, a tracker and a
// serial line — exactly what the lab has. The lab backend talks to the
// 2dTracker over HTTP and to the vehicle over a serial port in wall-clock
// time; the simulation backend (src/sim/sim_backend) runs the simulated lab in
// the same process on a simulated clock. The engine cannot tell them apart,
// and nothing on this interface carries simulator ground truth to the control
// path (truth() exists for the state model's "truth" field and the report only).

#include <atomic>
#include <optional>
#include <string>

#include "core/pose2.hpp"

namespace mecanum::service {

/// One answer of the tracker, as the host sees it.
struct TrackerReading {
  enum class Kind {
    kPose,     ///< the body was found
    kDropout,  ///< not found, timeout, unreachable, HTTP error status: no information
    kGarbage,  ///< an answer that is not the tracker's API: something is badly wrong
  };
  Kind kind = Kind::kDropout;
  double t_receive = 0;  ///< service time when it arrived
  Pose2 body;            ///< marker-pair frame, world (kPose only)
  double round_trip_ms = 0;
  std::string message;  ///< why not (dropout, garbage)
};

class VehicleBackend {
 public:
  virtual ~VehicleBackend() = default;
  /// Service time, s (the wall clock since start, or the simulated clock).
  [[nodiscard]] virtual double now() const = 0;
  /// Lets time pass until service time t. The simulation advances its world
  /// to t, paced at its speed factor against the wall clock; the lab sleeps.
  /// Returns early (false) when `stop` becomes true.
  virtual bool wait_until(double t, const std::atomic<bool>& stop) = 0;
  /// The newest tracker answer, if one arrived since the last call.
  virtual std::optional<TrackerReading> tracker() = 0;
  /// Bytes to the vehicle's serial port (never blocks for long: bounded).
  virtual void send(const std::string& bytes) = 0;
  /// Bytes the vehicle sent since the last call.
  virtual std::string receive() = 0;
  /// The serial port is open (false: unplugged, Bluetooth dropped).
  [[nodiscard]] virtual bool link_connected() const = 0;
  /// Simulation only: the true vehicle pose, for the state model and the report.
  [[nodiscard]] virtual std::optional<Pose2> truth() const { return std::nullopt; }
  /// One line for logs: "simulation (seed 3, 20x)", "lab: http://... + /dev/rfcomm0".
  [[nodiscard]] virtual std::string describe() const = 0;
  /// Simulated time runs only while the loop waits (planning may then take
  /// its time without the world moving on); false in the lab.
  [[nodiscard]] virtual bool simulated_clock() const { return false; }
};

}  // namespace mecanum::service
