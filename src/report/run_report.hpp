#pragma once
// The report of one drive: metrics.json, log.csv and plots (docs/report-format.md).
// Used by every command that drives (demo now; run and sim later), so all
// reports look alike.

#include <string>
#include <vector>

#include "core/pose2.hpp"
#include "core/result.hpp"
#include "core/twist2.hpp"
#include "planning/cspace.hpp"
#include "planning/scene.hpp"
#include "trajectory/trajectory.hpp"

namespace mecanum {

/// One control tick.
struct LogSample {
  double t = 0;
  Pose2 truth;     ///< NaN when unknown (real hardware)
  Pose2 estimate;  ///< what the controller used
  Pose2 reference;
  Twist2 command;  ///< vehicle frame
};

struct RunMetrics {
  bool reached = false;
  std::string stop_reason;  ///< "goal reached", or the error that stopped the run
  double final_position_error_mm = 0, final_heading_error_rad = 0;
  double rms_tracking_error_mm = 0, max_tracking_error_mm = 0;
  double min_clearance_mm = 0;  ///< of the true (else estimated) centre to the inflated obstacles
  double duration_s = 0, planned_duration_s = 0;
  double loop_rate_hz = 0, loop_jitter_ms = 0;
  int tracker_dropouts = 0, tracker_outliers = 0;
};

/// Computes the tracking metrics of a log against its trajectory and scene.
RunMetrics evaluate_run(const std::vector<LogSample>& log, const Trajectory& traj,
                        const Pose2& goal, const ConfigurationSpace& vehicle_space,
                        double position_tolerance_mm, double heading_tolerance_rad);

/// Writes metrics.json, log.csv, plan.svg/.png (scene, planned and driven path)
/// and run.svg/.png (pose, command and tracking error over time) into dir (created).
Result<bool> write_run_report(const std::string& dir, const Scene& scene,
                              const ConfigurationSpace& space,
                              const std::vector<Vec2>& planned_path, const Trajectory& traj,
                              const std::vector<LogSample>& log, const RunMetrics& metrics);

}  // namespace mecanum
