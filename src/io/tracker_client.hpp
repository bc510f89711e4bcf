#pragma once
// Client of the 2dTracker REST API (docs/tracker-api.md): keep-alive HTTP with
// timeouts and TCP_NODELAY, JSON validation, measured round-trip latency,
// typed errors; and a poller that fetches the vehicle's body at the loop rate
// in its own thread, so the control loop never waits for the network.
//
// Why typed errors: the caller must tell a dropout (the camera does not see
// the vehicle, the server is busy or restarting: bridge on odometry) from
// garbage (a server that answers 200 with something else: stop at once),
// and must not do it by matching message text.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>

#include <nlohmann/json.hpp>

#include "core/pose2.hpp"

namespace httplib {
class Client;
}

namespace mecanum::io {

enum class TrackerError {
  kNotFound,     ///< HTTP 404: no body matches (the camera does not see the vehicle)
  kTimeout,      ///< no (complete) answer within the timeout
  kUnreachable,  ///< connection refused or reset, no server there
  kHttpStatus,   ///< any other non-200 status (5xx: server trouble), whatever the body
  kGarbage,      ///< a 200 answer whose body is not JSON of the documented shape
  kBadUrl,       ///< connect(): the URL is not http://HOST[:PORT]
};

/// Short name of the error ("not found", "timeout", ...).
const char* tracker_error_name(TrackerError e);
/// Dropout-class errors: the tracker may well answer properly the next time
/// (everything but garbage and a bad URL). The estimator bridges them.
bool is_dropout(TrackerError e);

/// A value, or the typed reason there is none plus a message for people.
/// Shaped like mecanum::Result (operator bool, *, ->, error()), plus kind().
template <typename T>
class TrackerResult {
 public:
  static TrackerResult ok(T value) { return TrackerResult(std::move(value)); }
  static TrackerResult fail(TrackerError kind, std::string message) {
    return TrackerResult(kind, std::move(message));
  }
  [[nodiscard]] bool has_value() const { return value_.has_value(); }
  explicit operator bool() const { return has_value(); }
  const T& value() const& { return value_.value(); }
  const T& operator*() const& { return value_.value(); }
  const T* operator->() const { return &value_.value(); }
  T take() && { return std::move(value_.value()); }
  /// Why there is no value (empty when there is one).
  [[nodiscard]] const std::string& error() const { return error_; }
  /// The typed reason; only meaningful when there is no value.
  [[nodiscard]] TrackerError kind() const { return kind_; }

 private:
  explicit TrackerResult(T v) : value_(std::move(v)) {}
  TrackerResult(TrackerError k, std::string e) : error_(std::move(e)), kind_(k) {}
  std::optional<T> value_;
  std::string error_;
  TrackerError kind_ = TrackerError::kGarbage;
};

struct TrackerBody {
  Pose2 pose;       ///< body frame (large marker, axis to the small one), world
  double dist = 0;  ///< mm between the markers
  double round_trip_ms = 0;
  /// The server's frame time `t` (s, its own clock) when it sent one: the
  /// same frame fetched twice has the same t, so callers can drop repeats.
  std::optional<double> t_server;
};

struct TrackerClientOptions {
  /// Bounds connecting, sending and waiting for the answer.
  std::chrono::milliseconds timeout{200};
  /// Reuse one TCP connection for all requests. Off by default, measured: a
  /// server that writes an answer's header and body in two writes without
  /// TCP_NODELAY (cpp-httplib's default, so today's sim-world) holds the body
  /// until the client's delayed ACK, 44 ms per answer on a kept-alive
  /// connection whatever the client sets; a fresh connection is in quick-ACK
  /// mode and costs about 0.2 ms on loopback (one round trip on a LAN). Turn
  /// it on for a server known to send each answer in one write.
  bool keep_alive = false;
};

class TrackerClient {
 public:
  /// Answers larger than this are garbage (bounded memory and parse time).
  static constexpr std::size_t kMaxAnswerBytes = 64 * 1024;
  /// |x|, |y| beyond this (mm) are garbage: no lab is 100 m wide.
  static constexpr double kMaxCoordinate = 1e5;

  /// url: "http://HOST:PORT" (path ignored). timeout bounds connect and read.
  static TrackerResult<std::unique_ptr<TrackerClient>> connect(
      const std::string& url, std::chrono::milliseconds timeout = std::chrono::milliseconds(200));
  static TrackerResult<std::unique_ptr<TrackerClient>> connect(const std::string& url,
                                                               const TrackerClientOptions& options);
  ~TrackerClient();
  TrackerClient(const TrackerClient&) = delete;
  TrackerClient& operator=(const TrackerClient&) = delete;
  /// GET /data?body=DIST[$TOL]: the vehicle's body, or the typed reason why not.
  TrackerResult<TrackerBody> body(double dist, double tol = 0);
  /// GET path?query, parsed as JSON (markers, bodies, cameras, homography).
  TrackerResult<nlohmann::json> get_json(const std::string& target);
  /// Aborts a request in flight from another thread (it fails at once); the
  /// client stays usable. Used to stop a poller promptly.
  void interrupt();
  [[nodiscard]] const std::string& base() const { return base_; }

 private:
  TrackerClient(std::unique_ptr<httplib::Client> c, std::string base,
                std::chrono::milliseconds timeout);
  std::unique_ptr<httplib::Client> client_;
  std::string base_;
  std::chrono::milliseconds timeout_;
};

/// Polls the body at a fixed rate in a thread; latest() never blocks for the network.
class TrackerPoller {
 public:
  struct Sample {
    double t_receive = 0;                    ///< clock() when the answer arrived
    std::optional<TrackerBody> body;         ///< none: see error_kind and error
    std::string error;                       ///< message, empty with a body
    std::optional<TrackerError> error_kind;  ///< set exactly when there is no body
  };
  /// `clock` is the runtime's time base (seconds), called from the poller thread.
  TrackerPoller(std::unique_ptr<TrackerClient> client, double dist, double tol, double rate_hz,
                std::function<double()> clock);
  ~TrackerPoller();
  TrackerPoller(const TrackerPoller&) = delete;
  TrackerPoller& operator=(const TrackerPoller&) = delete;
  [[nodiscard]] std::optional<Sample> latest() const;
  [[nodiscard]] long requests() const { return requests_; }
  [[nodiscard]] long failures() const { return failures_; }
  /// Ends the thread: interrupts a request in flight and the wait between
  /// requests, so it returns within a few milliseconds whatever the tracker does.
  void stop();

 private:
  void loop();
  std::unique_ptr<TrackerClient> client_;
  double dist_, tol_, period_;
  std::function<double()> clock_;
  mutable std::mutex mutex_;
  std::optional<Sample> latest_;
  std::mutex wake_mutex_;
  std::condition_variable wake_;
  bool finished_ = false;  ///< the thread left its loop (guarded by wake_mutex_)
  std::atomic<bool> running_{true};
  std::atomic<long> requests_{0}, failures_{0};
  std::thread thread_;
};

}  // namespace mecanum::io
