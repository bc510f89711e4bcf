#pragma once
// Where mission planning runs. Planning can take longer than a control period
// (the planner's budget is up to a second), so the engine hands jobs to an
// executor and polls for the outcome; it never waits for one.
//  - InlineExecutor runs the job at once: the simulation, whose clock stands
//    still while the loop computes, so planning time costs no simulated time;
//  - ThreadExecutor runs it on a worker thread: the lab.
// A newer job supersedes an older one: only the newest outcome is returned.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/pose2.hpp"
#include "planning/planner.hpp"
#include "service/state.hpp"
#include "trajectory/trajectory.hpp"

namespace mecanum::service {

struct PlanJob {
  std::uint64_t ticket = 0;
  TrajectoryState from;  ///< where the new trajectory starts (pose, velocity)
  Pose2 goal;
  std::vector<Vec2> via;
  std::vector<double> leg_speed{};  ///< mm/s per leg from -> via... -> goal (0: none); empty = none
  std::vector<double> via_deviation{};  ///< mm per via point (0: the scene's); empty = none
  /// mm/s on every segment (0: the scene's limit): a warning field's slow-down.
  double speed_cap = 0;
  /// s of planner budget (0: the options'): replanning around detected
  /// obstacles must answer within 50 ms (docs/safety.md).
  double max_time = 0;
};

struct PlanOutcome {
  std::uint64_t ticket = 0;
  bool ok = false;
  /// The trajectory from a moving state would leave the free space: stop
  /// along the current path first, then plan from rest.
  bool needs_rest = false;
  std::string message;                ///< why not
  std::vector<std::string> warnings;  ///< for the operator: margin reduced (where), ...
  std::vector<Vec2> path;             ///< planned polyline, from .. via .. goal
  std::optional<Trajectory> trajectory;
  double compute_ms = 0;
};

/// Plans a job; `stop` fires when the job is no longer wanted (superseded).
using PlanFunction = std::function<PlanOutcome(const PlanJob&, const TerminationCondition& stop)>;

class PlanExecutor {
 public:
  virtual ~PlanExecutor() = default;
  virtual void submit(const PlanJob& job) = 0;
  /// The outcome of the newest job, once (empty while it runs).
  virtual std::optional<PlanOutcome> poll() = 0;
};

class InlineExecutor final : public PlanExecutor {
 public:
  explicit InlineExecutor(PlanFunction f) : f_(std::move(f)) {}
  /// Only queued: the tick that submits answers its command first; the job
  /// runs at the next poll (the simulated clock stands still meanwhile).
  void submit(const PlanJob& job) override {
    job_ = job;
    armed_ = false;
  }
  std::optional<PlanOutcome> poll() override {
    if (!job_) return std::nullopt;
    if (!armed_) {
      armed_ = true;
      return std::nullopt;
    }
    PlanOutcome out = f_(*job_, {});
    job_.reset();
    return out;
  }

 private:
  PlanFunction f_;
  std::optional<PlanJob> job_;
  bool armed_ = false;
};

class ThreadExecutor final : public PlanExecutor {
 public:
  explicit ThreadExecutor(PlanFunction f);
  ~ThreadExecutor() override;
  void submit(const PlanJob& job) override;
  std::optional<PlanOutcome> poll() override;

 private:
  void loop();
  PlanFunction f_;
  std::mutex mutex_;  ///< guards job_, done_, newest_; never held while planning
  std::condition_variable wake_;
  std::optional<PlanJob> job_;
  std::optional<PlanOutcome> done_;
  std::uint64_t newest_ = 0;
  bool running_ = true;
  /// The newest ticket and the shutdown, readable without the lock: a
  /// superseded search is cancelled within 32 steps instead of running out its budget.
  std::atomic<std::uint64_t> wanted_{0};
  std::atomic<bool> closing_{false};
  std::thread thread_;
};

}  // namespace mecanum::service
