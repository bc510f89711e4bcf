#pragma once
// Docking: the end of a mission, where the vehicle settles until its pose is
// known, and held, well below the tracker's per-sample noise.
//
//   settle ──wheels at rest──► average ──95 % bound inside the tolerance──► docked
//                                 │ a correction docks sooner than more samples
//                                 ▼
//                               move (one smooth, open-loop correction in the
//                                 │   vehicle frame: the wheels resolve 0.1 mm,
//                                 │   far finer than one tracker sample)
//                                 └──► settle ...        timeout ──► timed out
//
// Why averaging at rest: a tracker sample scatters by about 1 mm / 0.005 rad,
// but a vehicle at rest does not move, so the mean of n samples scatters by
// sigma / sqrt(n). The wheels say when it is at rest: two odometry readings
// that agree (encoders count 9.8 per mm). Samples far from the median are
// dropped (reflections the estimator's gate let through), the standard error
// comes from the scatter of the samples themselves (no assumed noise), and
// what was learnt before a correction is carried over along the wheels'
// motion with an uncertainty that grows with the move (slip, the rollers'
// sideways loss), so no sample is wasted. The wheels' motion comes from the
// encoder counts (control/count_odometry.hpp), not the report's pose, whose
// heading has whole milliradians.
//
// The end criterion is on the estimate's own uncertainty: the 95 % bound of
// the position error (|mean - goal| + 2.45 standard errors, chi-square with
// two degrees of freedom) and the 99.7 % bound of the heading error (|mean -
// goal| + 3.0 standard errors) inside the tolerances, both widened to
// Student's t (the scatter is pooled over the rest periods and still only
// estimated). Pure: time is an argument.

#include <cstddef>
#include <optional>
#include <vector>

#include "core/pose2.hpp"
#include "core/twist2.hpp"

namespace mecanum {

struct DockingConfig {
  double position_tolerance = 0.8;   ///< mm, 95 % bound of the final position error
  double heading_tolerance = 0.002;  ///< rad, 99.7 % bound of the final heading error
  double timeout = 3.0;              ///< s from the start of docking (the reference's end)
  std::size_t min_samples = 20;      ///< at rest before any decision
  std::size_t max_samples = 300;     ///< kept per rest period (bounded memory and cost)
  double position_z = 2.45;          ///< 95 % of a 2-D normal error (chi-square, 2 dof)
  /// 99.7 %, widened to Student's t for the estimated scatter: at 95 % about one run in 40
  /// ended above the tolerance (true), at 99 % about one in 100 (sweep-docking.sh).
  double heading_z = 3.0;
  /// A sample farther than this many robust standard deviations (1.4826 MAD)
  /// from the median of its rest period is an outlier.
  double outlier_sigmas = 4.0;
  double outlier_floor_position = 0.3, outlier_floor_heading = 0.002;  ///< mm, rad
  /// The correction: a triangular speed profile in the vehicle frame.
  double move_accel = 300.0;  ///< mm/s^2
  double move_alpha = 2.0;    ///< rad/s^2
  /// s (10 commands: the radio's latency jitter averages out; at 0.16 s the runs with a
  /// second or third correction were the ones past the planned end + 1.5 s).
  double min_move_time = 0.10;
  /// Relative error of a move as the wheels report it: slip 2 %, sideways loss 8 % for the
  /// position; the slip alone for the rotation (the sideways loss is the lateral motion's).
  double move_position_error = 0.12, move_heading_error = 0.02;
  double rest_position = 0.02;  ///< mm between two odometry readings: at rest
  double rest_heading = 1e-4;   ///< rad
  /// Samples captured while the vehicle still rolled out (or during a
  /// correction) are brought to its rest pose along the wheels' odometry (from
  /// the encoder counts: 0.1 mm, 0.09 mrad per count), if that moved them by at
  /// most this: the odometry errs by the slip (2 %) and the rollers' sideways
  /// loss (8 %), i.e. <= 0.24 mm / 0.1 mrad on the few samples near the limit. At 0.5 mm /
  /// 0.3 mrad, samples of a correction's last part and its roll-out were lost
  /// (`mecanum sim`, 15 scenes x 10 seeds: at 1 mm / 1 mrad 2 of 150 runs above
  /// planned + 1.5 s, at 2 mm / 2 mrad 0 and 2 of 150 in two repetitions).
  /// At 3 mm / 5 mrad (the reference's slow end too) the normalised error of the final
  /// heading estimate, (estimate - truth) / standard error, was 1.06 RMS over 184 runs
  /// against 0.98 with samples at rest only: the few biased samples do not show.
  double max_compensation = 3.0;           ///< mm
  double max_compensation_heading = 5e-3;  ///< rad
  /// s after the last moving command before odometry can show rest (radio latency, ramp).
  double command_delay = 0.03;
  /// s from a correction's end until two agreeing reports show rest (the motor's lag,
  /// the reports' age and period): what a correction costs beyond its own time.
  double settle_time = 0.2;
  double telemetry_period = 0.04;  ///< s between status requests while docking
  /// s before docking began whose samples and odometry count too (the engine
  /// keeps them): the reference's slow end, brought to the rest pose along the
  /// odometry within the allowance above like a roll-out's.
  double approach = 1.0;
};

/// What docking knows about the pose at rest.
struct DockingEstimate {
  Pose2 mean;                   ///< world frame
  double position_se = 0;       ///< mm, standard error per axis
  double heading_se = 0;        ///< rad
  double position_bound = 1e9;  ///< mm, 95 % bound of |mean - goal| error (as above)
  double heading_bound = 1e9;   ///< rad
  std::size_t samples = 0;      ///< used (all rest periods), outliers excluded
  std::size_t outliers = 0;     ///< dropped
  int moves = 0;                ///< corrections so far
};

class Docking {
 public:
  enum class Phase { kSettling, kAveraging, kMoving, kDocked, kTimedOut };

  /// Docking from t; samples and odometry from `cfg.approach` before it are taken.
  Docking(const DockingConfig& cfg, const Pose2& goal, double t);

  /// Wheel odometry measured at t (the firmware's own frame).
  void odometry(double t, const Pose2& odom);
  /// A tracker pose of the vehicle captured at t (world frame) that the estimator accepted.
  void sample(double t_capture, const Pose2& vehicle);
  /// One control period: the command (vehicle frame) until the next one.
  Twist2 tick(double t);

  [[nodiscard]] Phase phase() const { return phase_; }
  [[nodiscard]] bool finished() const {
    return phase_ == Phase::kDocked || phase_ == Phase::kTimedOut;
  }
  [[nodiscard]] const DockingEstimate& estimate() const { return est_; }
  [[nodiscard]] const DockingConfig& config() const { return cfg_; }

 private:
  struct Stamped {
    double t;
    Pose2 pose;
  };
  /// Mean and variance of the mean of one axis (x, y, heading - goal).
  struct Axis {
    double mean = 0, var = 1e18;
  };
  [[nodiscard]] bool at_rest() const;
  /// The odometry at t, linearly between readings (t within them).
  [[nodiscard]] std::optional<Pose2> odometry_at(double t) const;
  void update_estimate();
  void begin_move(double t);
  /// The correction's duration for a move by d (vehicle frame) and dphi.
  [[nodiscard]] double move_time(const Vec2& d, double dphi) const;
  /// Tracker samples per second in this rest period.
  [[nodiscard]] double sample_rate() const;
  Twist2 tick_impl(double t);

  DockingConfig cfg_;
  Pose2 goal_;
  double t_start_;
  Phase phase_ = Phase::kSettling;
  std::vector<Stamped> odometry_;  ///< readings since the window opened (bounded)
  std::vector<Stamped> samples_;   ///< tracker samples since the window opened (bounded)
  double window_ = 0;              ///< samples and odometry from here on belong to this rest
  /// What was learnt before the last correction, at the odometry reading it referred to.
  std::optional<Pose2> prior_odometry_;
  Axis prior_[3];
  Axis current_[3];                       ///< the fused estimate
  Axis prior_carried_[3];                 ///< the prior as carried to this rest
  double per_sample_var_[3] = {1, 1, 1};  ///< pooled over the rest periods
  /// Squared deviations from their period's mean and degrees of freedom:
  /// of the periods before the last correction, and of the current one.
  double prior_sq_[3] = {0, 0, 0}, window_sq_[3] = {0, 0, 0};
  double prior_dof_ = 0, window_dof_ = 0;
  double prior_unit_[3] = {1, 1, 1};  ///< the per-sample variance prior_ was computed with
  std::size_t prior_samples_ = 0, window_samples_ = 0;
  DockingEstimate est_;
  double move_t0_ = 0, move_t_ = 0;  ///< the correction under way: a triangle
  Twist2 move_peak_{};
};

const char* docking_phase_name(Docking::Phase p);

}  // namespace mecanum
