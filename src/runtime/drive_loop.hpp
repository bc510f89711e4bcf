#pragma once
// One control tick of the main job, free of I/O and clocks: the caller brings
// the time, the newest tracker pose and the link's health; the loop estimates
// the pose, follows the trajectory with the pose controller and decides when
// to stop. The lockstep simulation (mecanum sim) and the real-time runtime
// (mecanum run) drive the very same object.

#include <optional>
#include <string>

#include "control/estimator.hpp"
#include "control/marker_mount.hpp"
#include "control/pose_controller.hpp"
#include "kinematics/mecanum.hpp"
#include "trajectory/trajectory.hpp"

namespace mecanum {

struct DriveConfig {
  double rate_hz = 100.0;
  PoseControllerGains gains;
  MecanumConfig kinematics = MecanumConfig::nexus_vendor();
  MarkerMount mount;
  EstimatorConfig estimator;
  double max_deviation = 100.0;     ///< mm from the reference before a controlled stop
  double position_tolerance = 5.0;  ///< mm at the goal
  double heading_tolerance = 0.01;  ///< rad at the goal
  double settle_limit = 5.0;        ///< s after the trajectory's end to reach the tolerance
  /// The estimate must be this much inside the tolerances (mm, rad) before the
  /// loop ends, so that the true pose — which differs by the estimation error —
  /// is inside them too.
  double goal_margin_position = 2.0, goal_margin_heading = 0.003;
  double link_timeout = 0.3;  ///< s without a reply from the vehicle
  /// s: the feed-forward velocity is taken this far ahead on the trajectory, to
  /// make up for the wheels' lag (motor time constant, PI, radio) so that the
  /// vehicle does not trail its reference by v * lag.
  double feedforward_lead = 0.06;
  /// 1/s^2: integral action on the position error (world frame). The P-only
  /// pose controller leaves a steady error of v_loss / kp when the wheels slip
  /// (Mecanum rollers lose several percent sideways); a small integral removes
  /// it. 0 = the pure P controller of the foundation.
  double ki = 0.5;
  double integral_limit = 60.0;  ///< mm*s, bounds the integral (anti-windup)
  bool hold = false;             ///< keep holding the goal instead of ending
};

enum class DriveStatus {
  kRunning,
  kReached,
  kPoseLost,
  kLinkLost,
  kDeviation,
  kTrackerGarbage,
  kNotSettled,
  kAborted
};

/// Name of the status, and the exit code the CLI uses for it.
const char* drive_status_name(DriveStatus s);
int drive_status_exit_code(DriveStatus s);

struct DriveInput {
  double t = 0;                  ///< s since the start of the drive
  std::optional<Pose2> tracker;  ///< newest tracker body pose, if a new one arrived
  double tracker_capture_t = 0;  ///< when it was captured (receive time - latency)
  bool tracker_garbage = false;  ///< the tracker answered nonsense
  double last_reply_t = 0;       ///< when the vehicle last answered
};

struct DriveOutput {
  DriveStatus status = DriveStatus::kRunning;
  Twist2 command;  ///< vehicle frame; zero when stopping
  Pose2 estimate, reference;
  std::string message;  ///< why it stopped
};

class DriveLoop {
 public:
  /// `first_body` is the tracker pose the trajectory was planned from, captured at `t_first`.
  DriveLoop(const Trajectory& trajectory, const Pose2& goal, const DriveConfig& cfg, double t_first,
            const Pose2& first_body);
  DriveOutput tick(const DriveInput& in);
  [[nodiscard]] const Estimator& estimator() const { return estimator_; }

 private:
  const Trajectory& traj_;
  Pose2 goal_;
  DriveConfig cfg_;
  Estimator estimator_;
  DriveStatus status_ = DriveStatus::kRunning;
  Vec2 integral_{};
  double last_t_ = 0;
};

}  // namespace mecanum
