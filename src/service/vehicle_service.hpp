#pragma once
// The vehicle service: one process that owns the vehicle for hours. A loop
// thread runs the mission engine at the control rate against a backend (the
// lab, or the simulated lab); front ends (HTTP API, event stream, console,
// VDA 5050) call the thread-safe commands below and read state snapshots.
//
// Threads and locks: commands are queued under a mutex that only ever guards
// the queue, and applied by the loop at the start of its next tick; the
// caller waits for the answer (bounded). Snapshots are immutable values
// handed over by pointer swap. Nothing the loop waits on is held by I/O.

#include <array>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "core/result.hpp"
#include "service/engine.hpp"
#include "service/vehicle_backend.hpp"

namespace mecanum::service {

struct ServiceConfig {
  EngineConfig engine;
  /// Samples kept for the session report; beyond, every second one is dropped
  /// (the log thins out evenly instead of growing without bound).
  std::size_t log_limit = 1 << 21;
  double command_timeout = 1.0;  ///< s of wall time a front end waits for the loop's answer
  /// A scripted session on a simulated clock that runs as fast as it can (`mecanum sim`):
  /// while the engine is ready, idle and at rest and no command is queued, the loop does
  /// not advance the clock. The script's next command then comes at a defined service time
  /// (the tick after start-up, or after the last mission ended), not after however much
  /// simulated time passed while the front end's thread was scheduled: a scene's obstacles
  /// move on their own clock, so a mission that began 0.1 s or 2.9 s into the run met a
  /// different scene. Any command (shutdown included) moves the clock on. Only on a
  /// simulated clock (a wall clock does not stand still), and meant for one not paced
  /// against the wall (`--speed 0`): a paced one would catch up after the hold.
  bool hold_while_idle = false;
};

/// One control tick of the session log.
/// The firmware's newest status report at a tick (plant identification reads it).
struct TelemetrySample {
  double t = 0;                         ///< s, service time it arrived
  Twist2 ramped;                        ///< the firmware's ramped twist, vehicle frame
  std::array<double, 4> wheel_speed{};  ///< measured, mm/s per channel
  Pose2 odometry;                       ///< the firmware's odometry frame
};

struct SessionSample {
  TickRecord tick;
  std::optional<Pose2> truth;  ///< simulation only
  /// This tick's tracker answer as the vehicle pose (raw, before the estimator), if one came.
  std::optional<Pose2> tracker;
  std::optional<TelemetrySample> telemetry;
};

class VehicleService {
 public:
  VehicleService(const Scene& scene, std::unique_ptr<VehicleBackend> backend,
                 const ServiceConfig& cfg);
  ~VehicleService();
  VehicleService(const VehicleService&) = delete;
  VehicleService& operator=(const VehicleService&) = delete;

  /// Test and what-if hook, called on the loop thread before every tick with
  /// the service time (fault injection into a simulated backend). Set before start().
  void set_tick_hook(std::function<void(double t)> hook) { hook_ = std::move(hook); }

  /// Starts the loop and returns once the vehicle is found (several agreeing
  /// tracker samples) and the firmware answered — or why not, after the
  /// start-up timeouts or as soon as `abort` is set.
  Result<bool> start(const std::atomic<bool>& abort);

  CommandResult submit(const MissionRequest& req);
  CommandResult pause();
  CommandResult resume();
  CommandResult cancel();
  CommandResult estop();
  CommandResult unlock();
  /// The operator's virtual obstacles, the whole set (MissionEngine::set_virtual_obstacles).
  CommandResult set_obstacles(const std::vector<Obstacle>& obstacles);

  /// The newest state (never null after construction).
  [[nodiscard]] std::shared_ptr<const ServiceState> state() const;
  /// Missions that ended, oldest first (a copy).
  [[nodiscard]] std::vector<MissionInfo> history() const;

  /// Controlled stop along the path, a stop command to the firmware, then the
  /// loop ends. Bounded in time; idempotent.
  void shutdown();
  /// After shutdown: the session log.
  [[nodiscard]] const std::vector<SessionSample>& log() const { return log_; }
  [[nodiscard]] const Scene& scene() const { return engine_.scene(); }
  [[nodiscard]] const MissionEngine& engine() const { return engine_; }
  [[nodiscard]] VehicleBackend& backend() { return *backend_; }
  [[nodiscard]] double loop_overruns() const { return overruns_; }

 private:
  using Action = std::function<CommandResult(MissionEngine&, double)>;
  struct Pending {
    Action action;
    std::promise<CommandResult> done;
  };
  CommandResult call(Action a);
  void loop();
  /// Applies the queued commands; their answers are given after the tick.
  std::vector<std::pair<std::shared_ptr<Pending>, CommandResult>> drain(double t);
  void record(const std::optional<TrackerReading>& tracker);
  /// ServiceConfig::hold_while_idle: nothing to do until a command comes (loop thread).
  bool idle_without_commands();

  ServiceConfig cfg_;
  std::unique_ptr<VehicleBackend> backend_;
  MissionEngine engine_;
  std::function<void(double)> hook_;

  std::mutex queue_mutex_;  ///< guards queue_ only
  std::deque<std::shared_ptr<Pending>> queue_;
  /// Signalled when a command is queued or the loop is to stop (the idle hold waits on it).
  std::condition_variable queue_changed_;

  mutable std::mutex state_mutex_;  ///< guards the pointer swap of state_ and history_
  std::shared_ptr<const ServiceState> state_;
  std::vector<MissionInfo> history_;

  std::vector<SessionSample> log_;
  std::size_t log_stride_ = 1, log_skip_ = 0;
  std::string startup_status_;  ///< guarded by state_mutex_
  std::atomic<bool> stop_loop_{false}, running_{false}, engine_ready_{false}, engine_rest_{true};
  std::atomic<long> overruns_{0};
  std::thread thread_;
  bool shut_down_ = false;
};

}  // namespace mecanum::service
