#pragma once
// State estimator of the runtime: fuses tracker poses with the vehicle's own
// motion (wheel odometry from the firmware's telemetry; the commanded motion
// where no odometry has arrived).
//
//  - latency: a tracker pose describes the vehicle at its capture time; it is
//    compared with the estimate *at that time* (kept in a short history) and
//    the correction is carried forward to now along the recorded motion;
//  - odometry: the wheels' motion between two readings replaces the
//    commanded motion over that interval (the readings arrive late, with the
//    time they were measured; only their differences count, so the
//    odometry's own frame does not matter);
//  - outliers: a pose farther from the prediction than the vehicle can have
//    moved since the tracker last said anything (speed, acceleration, noise)
//    is rejected; the estimate rides on the wheels meanwhile;
//  - disagreement: a spurious reflection is not noise around the truth but a
//    ghost that agrees with itself, often a constant offset that moves with
//    the vehicle exactly as the wheels say. It looks like a vehicle that was
//    displaced in one frame, and no tracker/wheel test can tell the two apart
//    at first. Neither is followed: the rejected samples are bridged on the
//    wheels, and when no pose was accepted for `bridge_time` while the
//    tracker keeps reporting, the status becomes kDisagreement (kLost when it
//    reports nothing), so that the caller stops the vehicle. Only a cluster of
//    rejected samples that agree with each other and with the wheels' motion
//    (the same offset throughout) for `resync_time` — longer than reflections
//    last — re-synchronises the estimate to the tracker (kResynced);
//  - dropouts: between poses the estimate is predicted from the wheels; with
//    no accepted pose for `bridge_time` the pose is declared lost.
//
// Time is an argument everywhere (no clock inside), so lockstep simulation,
// real-time runs and tests share this code unchanged. Memory is bounded by
// `history` seconds of events (and a hard cap on their number).

#include <cstddef>
#include <deque>
#include <optional>
#include <utility>

#include "core/pose2.hpp"
#include "core/twist2.hpp"

namespace mecanum {

struct EstimatorConfig {
  double latency =
      0.020;  ///< s, tracker capture -> availability (used when only receive times are known)
  double bridge_time = 0.300;  ///< s without an accepted pose before the pose counts as lost
  double gain = 0.4;           ///< share of the innovation applied per pose (noise smoothing)
  double max_speed = 700.0;    ///< mm/s the vehicle can reach (gating)
  double max_accel = 3000.0;   ///< mm/s^2 (gating: what the wheels cannot explain)
  double gate_margin = 25.0;   ///< mm added to the gate (tracker noise, model error)
  double gate_heading = 0.25;  ///< rad
  /// Re-synchronisation: a cluster of at least `resync_after` rejected samples
  /// whose offsets from the wheel-predicted estimate agree within
  /// `cluster_position` / `cluster_heading`, lasting `resync_time`.
  int resync_after = 10;
  double resync_time = 2.0;       ///< s; reflections seen last up to about 1 s
  double cluster_position = 8.0;  ///< mm (tracker noise sigma 1 mm per axis)
  double cluster_heading = 0.04;  ///< rad (noise sigma 0.005 rad)
  double history = 1.0;           ///< s of estimate history kept for latency compensation
  double max_odometry_gap = 0.5;  ///< s; a longer gap between readings only re-anchors
  /// rad/s; odometry readings implying more (or more than twice max_speed)
  /// are a restart of the odometry, not a motion, and only re-anchor.
  double max_turn_rate = 10.0;
};

/// What the estimate rests on at a given time.
enum class EstimatorStatus {
  kUninitialised,  ///< no pose yet
  kTracking,       ///< tracker poses accepted within bridge_time, none rejected since
  kBridging,       ///< within bridge_time, but the tracker disagrees since: on the wheels
  kLost,           ///< no accepted pose for bridge_time, and the tracker reports nothing
  kDisagreement,   ///< no accepted pose for bridge_time while the tracker keeps reporting
                   ///< poses the wheels cannot explain (reflection, or the vehicle was moved)
                   ///< for at least half the bridge time
};

const char* estimator_status_name(EstimatorStatus s);

class Estimator {
 public:
  enum class Update { kInitialised, kAccepted, kRejected, kResynced, kStale, kInvalid };

  explicit Estimator(const EstimatorConfig& cfg = {}) : cfg_(cfg) {}

  /// (Re)starts the estimate at `pose` (world frame) at time t, e.g. from a
  /// PoseAcquisition. Forgets history and disagreement; keeps the counters.
  void initialise(double t, const Pose2& pose);
  /// The commanded body twist (vehicle frame) in force from time t on.
  void command(double t, const Twist2& body);
  /// Wheel odometry measured at t: the pose in the odometry's own frame (the
  /// firmware's O:x,y,phi since power-up). Non-finite readings are ignored.
  void odometry(double t, const Pose2& odom);
  /// A tracker pose of the vehicle captured at t_capture (world frame). The
  /// first one initialises the estimate (prefer initialise() with an acquired pose).
  Update measurement(double t_capture, const Pose2& pose);
  /// The estimate predicted to time t (>= the last event).
  [[nodiscard]] Pose2 pose_at(double t) const;
  [[nodiscard]] bool initialised() const { return !history_.empty(); }
  [[nodiscard]] EstimatorStatus status(double t) const;
  /// No accepted pose for longer than bridge_time (or never one): kLost,
  /// kDisagreement or kUninitialised.
  [[nodiscard]] bool lost(double t) const {
    return !initialised() || t - last_accepted_ > cfg_.bridge_time;
  }
  /// Mean offset (tracker minus estimate: x, y in mm, phi in rad) of the
  /// current cluster of disagreeing samples, if there is one.
  [[nodiscard]] std::optional<Pose2> disagreement() const;

  [[nodiscard]] std::size_t accepted() const { return accepted_; }
  [[nodiscard]] std::size_t rejected() const { return rejected_; }
  [[nodiscard]] std::size_t resyncs() const { return resyncs_; }

 private:
  struct Entry {
    double t;
    Pose2 pose;        ///< estimate at t (after `correction`)
    Twist2 body;       ///< motion in force from t on (command, or odometry once known)
    Pose2 correction;  ///< tracker correction applied at t (rotation phi, then shift x, y)
  };
  /// Rejected samples that agree with each other (offsets from the estimate).
  struct Cluster {
    int count = 0, strays = 0;
    double t_first = 0, t_last = 0;
    Pose2 first, sum;  ///< offsets (x, y, phi)
    [[nodiscard]] Pose2 mean() const;
    /// Adds an offset; true when it joined, false when it went astray (or restarted).
    bool add(double t, const Pose2& offset, double tol_pos, double tol_phi);
  };
  /// Estimate at time t from the history (t within it or after its end).
  [[nodiscard]] Pose2 predict(double t) const;
  /// Index of the entry at exactly t, inserted if needed (t >= the first entry).
  std::size_t split(double t);
  /// Recomputes the poses after entry i from its pose along the recorded motion.
  void replay(std::size_t i);
  /// Moves the estimate at entry i to `corrected` (and everything after it with it).
  void correct(std::size_t i, const Pose2& corrected);
  void prune();

  EstimatorConfig cfg_;
  std::deque<Entry> history_;
  double last_accepted_ = -1e300;
  double last_judged_ = -1e300;     ///< capture time of the newest sample accepted or rejected
  double last_rejected_ = -1e300;   ///< capture time of the newest rejected sample
  double first_rejected_ = -1e300;  ///< capture time of the first rejection in the current row
  int rejections_in_row_ = 0;
  Cluster cluster_;
  std::optional<std::pair<double, Pose2>> last_odometry_;
  std::size_t accepted_ = 0, rejected_ = 0, resyncs_ = 0;
};

}  // namespace mecanum
