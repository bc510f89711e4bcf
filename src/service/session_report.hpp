#pragma once
// The report of a whole service session (docs/report-format.md): metrics.json
// (the session and every mission), log.csv (every recorded tick) and plots
// (plan view of the driven path with every mission's goal; pose, command and
// tracking error over time).

#include <string>
#include <vector>

#include "core/result.hpp"
#include "planning/scene.hpp"
#include "service/vehicle_service.hpp"

namespace mecanum::service {

struct MissionMetrics {
  MissionInfo mission;
  double rms_tracking_error_mm = 0, max_tracking_error_mm = 0;
  /// From the true pose in simulation (NaN in the lab).
  double true_final_position_error_mm = NAN, true_final_heading_error_rad = NAN;
};

struct SessionMetrics {
  std::string scene, backend, stop_reason;
  double duration_s = 0, loop_rate_hz = 0, loop_jitter_ms = 0;
  long ticks = 0, overruns = 0;
  int reached = 0, failed = 0, cancelled = 0;
  double rms_tracking_error_mm = 0, max_tracking_error_mm = 0;  ///< while moving
  double min_clearance_mm = NAN;  ///< true (else estimated) centre to the physical obstacles
  bool contact = false;           ///< min_clearance <= 0
  /// True vehicle disc to the nearest dynamic obstacle present (simulation; NaN: none).
  double dynamic_min_clearance_mm = NAN;
  /// The same while the true vehicle moves faster than kMovingSpeed: issue 11's judged
  /// outcome (an obstacle that walks into the vehicle at rest counts above, not here).
  double dynamic_min_clearance_moving_mm = NAN;
  int protective_stops = 0, slowdowns = 0, replans = 0;  ///< obstacle safety
  double time_lost_s = 0;  ///< s at rest for obstacles (protective stops, blocked)
  TrackerInfo tracker;
  std::vector<ServiceError> errors;
  std::vector<MissionMetrics> missions;
};

/// mm/s: the true speed above which the vehicle counts as moving for
/// dynamic_min_clearance_moving_mm (from consecutive true poses).
inline constexpr double kMovingSpeed = 20.0;

SessionMetrics evaluate_session(const Scene& scene, const std::vector<SessionSample>& log,
                                const std::vector<MissionInfo>& missions);

Result<bool> write_session_report(const std::string& dir, const Scene& scene,
                                  const std::vector<SessionSample>& log,
                                  const SessionMetrics& metrics);

}  // namespace mecanum::service
