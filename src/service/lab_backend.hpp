#pragma once
// The lab as a VehicleBackend: the overhead tracker over HTTP (polled in its
// own thread) and the vehicle on a serial port (written and read in its own
// thread), on the wall clock. The control loop only exchanges values with the
// two threads under short locks that no I/O ever holds.

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>

#include "core/result.hpp"
#include "io/serial_port.hpp"
#include "io/tracker_client.hpp"
#include "service/vehicle_backend.hpp"

namespace mecanum::service {

struct LabConfig {
  std::string tracker_url = "http://127.0.0.1:1201";
  double body_distance = 53.0;   ///< mm between the vehicle's two markers
  double body_tolerance = 10.0;  ///< mm
  std::string serial = "/dev/rfcomm0";
  int baud = 57600;
  double poll_rate_hz = 100.0;
};

class LabBackend final : public VehicleBackend {
 public:
  /// Connects to the tracker and starts both threads; the serial port is
  /// opened (and reopened after a loss) by the I/O thread.
  static Result<std::unique_ptr<LabBackend>> create(const LabConfig& cfg);
  ~LabBackend() override;

  [[nodiscard]] double now() const override;
  bool wait_until(double t, const std::atomic<bool>& stop) override;
  std::optional<TrackerReading> tracker() override;
  void send(const std::string& bytes) override;
  std::string receive() override;
  [[nodiscard]] bool link_connected() const override { return connected_; }
  [[nodiscard]] std::string describe() const override;

 private:
  LabBackend(const LabConfig& cfg, std::unique_ptr<io::TrackerClient> client);
  void serial_loop();

  LabConfig cfg_;
  std::chrono::steady_clock::time_point t0_;
  std::unique_ptr<io::TrackerPoller> poller_;
  double last_sample_ = -1;

  io::SerialLink link_;
  std::mutex mutex_;  ///< guards outbox_ and inbox_ only (never held during I/O)
  std::condition_variable wake_;
  std::string outbox_, inbox_;
  std::atomic<bool> connected_{false}, running_{true};
  std::thread serial_thread_;
};

}  // namespace mecanum::service
