#pragma once
// Client of the 2dTracker REST API (docs/tracker-api.md): keep-alive HTTP with
// timeouts, JSON validation, measured round-trip latency; and a poller that
// fetches the vehicle's body at the loop rate in its own thread, so the
// control loop never waits for the network.

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "core/pose2.hpp"
#include "core/result.hpp"

namespace httplib {
class Client;
}

namespace mecanum::io {

struct TrackerBody {
  Pose2 pose;       ///< body frame (large marker, axis to the small one), world
  double dist = 0;  ///< mm between the markers
  double round_trip_ms = 0;
};

class TrackerClient {
 public:
  /// url: "http://HOST:PORT" (path ignored). timeout bounds connect and read.
  static Result<std::unique_ptr<TrackerClient>> connect(
      const std::string& url, std::chrono::milliseconds timeout = std::chrono::milliseconds(200));
  ~TrackerClient();
  /// GET /data?body=DIST[$TOL]: the vehicle's body, or why not ("not found", timeout, garbage).
  Result<TrackerBody> body(double dist, double tol = 0);
  /// GET path?query, parsed as JSON (markers, bodies, cameras, homography).
  Result<nlohmann::json> get_json(const std::string& target);
  [[nodiscard]] const std::string& base() const { return base_; }

 private:
  TrackerClient(std::unique_ptr<httplib::Client> c, std::string base);
  std::unique_ptr<httplib::Client> client_;
  std::string base_;
};

/// Polls the body at a fixed rate in a thread; latest() never blocks for the network.
class TrackerPoller {
 public:
  struct Sample {
    double t_receive;                 ///< clock() when the answer arrived
    std::optional<TrackerBody> body;  ///< none: not found / error (see error)
    std::string error;
  };
  /// `clock` is the runtime's time base (seconds), called from the poller thread.
  TrackerPoller(std::unique_ptr<TrackerClient> client, double dist, double tol, double rate_hz,
                std::function<double()> clock);
  ~TrackerPoller();
  [[nodiscard]] std::optional<Sample> latest() const;
  [[nodiscard]] long requests() const { return requests_; }
  [[nodiscard]] long failures() const { return failures_; }
  void stop();

 private:
  void loop();
  std::unique_ptr<TrackerClient> client_;
  double dist_, tol_, period_;
  std::function<double()> clock_;
  mutable std::mutex mutex_;
  std::optional<Sample> latest_;
  std::atomic<bool> running_{true};
  std::atomic<long> requests_{0}, failures_{0};
  std::thread thread_;
};

}  // namespace mecanum::io
