#pragma once
// State estimator of the runtime: fuses tracker poses with the commanded motion.
//
//  - latency: a tracker pose describes the vehicle at its capture time; it is
//    compared with the estimate *at that time* (kept in a short history) and
//    the correction is carried forward to now along the commanded motion;
//  - outliers: a pose farther from the prediction than the vehicle can have
//    moved (speed, acceleration, tracker noise) is rejected and counted; after
//    `resync_after` rejections in a row the tracker is believed again (the
//    vehicle was pushed or slipped, and the tracker is the only truth);
//  - dropouts: between poses the estimate is predicted from the commands; with
//    no accepted pose for `bridge_time` the pose is declared lost.
//
// Time is an argument everywhere (no clock inside), so lockstep simulation,
// real-time runs and tests share this code unchanged.

#include <cstddef>
#include <deque>

#include "core/pose2.hpp"
#include "core/twist2.hpp"

namespace mecanum {

struct EstimatorConfig {
  double latency =
      0.020;  ///< s, tracker capture -> availability (used when only receive times are known)
  double bridge_time = 0.300;  ///< s without an accepted pose before the pose counts as lost
  double gain = 0.4;           ///< share of the innovation applied per pose (noise smoothing)
  double max_speed = 700.0;    ///< mm/s the vehicle can reach (gating)
  double max_accel = 3000.0;   ///< mm/s^2 (gating: what commands cannot explain)
  double gate_margin = 25.0;   ///< mm added to the gate (tracker noise, model error)
  double gate_heading = 0.25;  ///< rad
  int resync_after = 10;       ///< consecutive rejections before the tracker is trusted again
  double history = 1.0;        ///< s of estimate history kept for latency compensation
};

class Estimator {
 public:
  enum class Update { kInitialised, kAccepted, kRejected, kResynced, kStale };

  explicit Estimator(const EstimatorConfig& cfg = {}) : cfg_(cfg) {}

  /// The commanded body twist (vehicle frame) in force from time t on.
  void command(double t, const Twist2& body);
  /// A tracker pose of the vehicle captured at t_capture (world frame).
  Update measurement(double t_capture, const Pose2& pose);
  /// The estimate predicted to time t (>= the last event).
  [[nodiscard]] Pose2 pose_at(double t) const;
  [[nodiscard]] bool initialised() const { return !history_.empty(); }
  /// No accepted pose for longer than bridge_time (or never one).
  [[nodiscard]] bool lost(double t) const {
    return !initialised() || t - last_accepted_ > cfg_.bridge_time;
  }

  [[nodiscard]] std::size_t accepted() const { return accepted_; }
  [[nodiscard]] std::size_t rejected() const { return rejected_; }

 private:
  struct Entry {
    double t;
    Pose2 pose;   ///< estimate at t
    Twist2 body;  ///< command in force from t on
  };
  /// Estimate at time t from the history (t within it or after its end).
  [[nodiscard]] Pose2 predict(double t) const;
  void push(double t, const Pose2& pose, const Twist2& body);

  EstimatorConfig cfg_;
  std::deque<Entry> history_;
  double last_accepted_ = -1e300;
  int rejections_in_row_ = 0;
  std::size_t accepted_ = 0, rejected_ = 0;
};

}  // namespace mecanum
