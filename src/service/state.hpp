#pragma once
// The one state model of the vehicle service: what the engine publishes after
// every tick and every front end (HTTP API, event stream, console, VDA 5050)
// reads. A plain value: copied out of the loop, never shared with it.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/pose2.hpp"
#include "core/twist2.hpp"
#include "io/vehicle_reply.hpp"
#include "planning/scene.hpp"

namespace mecanum::service {

/// idle → moving ⇄ paused → stopping → idle; fault and estop are latched
/// until unlock (the vehicle never restarts by itself).
enum class Mode { kIdle, kMoving, kPaused, kStopping, kFault, kEstop };
const char* mode_name(Mode m);

enum class MissionStatus { kPlanning, kActive, kPaused, kReached, kCancelled, kFailed };
const char* mission_status_name(MissionStatus s);

/// Faults the service tells apart (front ends map them to codes; the message says the detail).
enum class FaultCode {
  kPoseLost,             ///< no valid tracker pose for longer than the bridge time
  kTrackerDisagreement,  ///< the tracker consistently disagrees with the wheels (reflection,
                         ///< pushed)
  kTrackerGarbage,       ///< the tracker answered something that is not its API
  kLinkSilent,           ///< motion commands are not acknowledged
  kLinkRejected,         ///< the firmware answered error:N to a motion command
  kFirmwareAlarm,        ///< ALARM:N from the firmware
  kFirmwareTimeout,      ///< the firmware's command watchdog stopped the vehicle
  kFirmwareReboot,       ///< the firmware started again mid-run ([VER:...] unasked)
  kLinkGarbage,          ///< the vehicle sends lines that are not its protocol
  kLinkDisconnected,     ///< the serial port went away
  kDeviation,            ///< too far from the reference: blocked or slipping
  kNotSettled,           ///< the goal tolerance was not reached in time
  kPlanning,             ///< no path / no trajectory for the mission
  kEstop,                ///< E-stop requested
};
const char* fault_code_name(FaultCode c);

struct ServiceError {
  FaultCode code;
  std::string message;
  double t = 0;  ///< service time when it was raised
};

/// Something an operator wants to see in a log: mission started/ended, replans, faults.
struct ServiceEvent {
  std::uint64_t seq = 0;  ///< increasing; front ends show the ones they have not seen
  double t = 0;
  std::string text;
};

struct MissionInfo {
  std::uint64_t id = 0;
  MissionStatus status = MissionStatus::kPlanning;
  std::string end_reason;  ///< for ended missions: "reached", "cancelled", "failed: <fault>"
  Pose2 goal;
  std::vector<Vec2> via;
  std::vector<double> leg_speed{};      ///< mm/s per leg (0: none); empty = no caps
  std::vector<double> via_deviation{};  ///< mm per via point (0: the scene's); empty = none
  double progress = 0.0;                ///< 0..1 along the current path
  double eta_s = 0.0;                   ///< s until the reference ends (0 when paused or ended)
  double started_t = 0, ended_t = 0;
  int replans = 0;
  /// Via points the reference has passed, in order (per-node progress for
  /// front ends that report waypoints, e.g. VDA 5050's nodeStates).
  std::size_t via_passed = 0;
  double total_length = 0;  ///< mm of the mission's first path (progress is measured against it)
  /// s the mission's first trajectory takes (none before it has one; later plans around
  /// obstacles detected on the way leave it), and the time it has stood still for
  /// obstacles: a mission that took planned + blocked + a few seconds lost only its
  /// detours and restarts.
  std::optional<double> planned_duration_s;
  double blocked_s = 0;
  /// Set when the mission ended: true pose error is not known here (only the estimate).
  double final_position_error_mm = 0, final_heading_error_rad = 0;
  /// Goal tolerances of this mission (mm, rad): the 95 % bound docking must reach.
  double position_tolerance_mm = 0, heading_tolerance_rad = 0;
  /// Docking at the goal: "" (not yet), "settling", "averaging", "correcting", "docked",
  /// "timed_out"; its 95 % bounds (mm, rad), samples averaged and corrections made.
  std::string docking;
  double docking_bound_mm = 0, docking_bound_rad = 0;
  std::size_t docking_samples = 0;
  int docking_moves = 0;
  [[nodiscard]] bool ended() const {
    return status == MissionStatus::kReached || status == MissionStatus::kCancelled ||
           status == MissionStatus::kFailed;
  }
};

struct FirmwareInfo {
  std::string state = "unknown";  ///< Idle, Run, Timeout, Alarm (the firmware's own words)
  bool link_ok = false;
  double last_reply_ms = -1;  ///< ms since the last reply (-1: never)
  std::string version;
  bool have_telemetry = false;
  double wheel_speed[4] = {0, 0, 0, 0};  ///< mm/s per channel, from the status report
  Pose2 odometry;                        ///< the firmware's own odometry frame
  /// The sonars of the newest status report (sensor i = bus address 0x11 + i; ages as the
  /// firmware counted them when it sent the report). has_sonar: the firmware reports them.
  std::array<io::SonarReading, 4> sonar{};
  bool has_sonar = false;
  double sonar_report_t = 0;  ///< s, service time the report carrying them arrived
};

struct TrackerInfo {
  bool ok = false;
  double age_ms = -1;  ///< ms since the last accepted pose (-1: never)
  long accepted = 0, rejected = 0, dropouts = 0;
};

/// Obstacle safety (the sonars' layer and fields, docs/safety.md).
enum class SafetyMode {
  kClear,           ///< nothing in the fields (or at rest)
  kSlow,            ///< something in the warning field, a blind sector: driving slower
  kProtectiveStop,  ///< something in the protective field: braking along the path, waiting
  kBlocked,         ///< stopped, and no way around is known: retrying
};
const char* safety_mode_name(SafetyMode m);

struct SonarState {
  std::uint8_t address = 0;
  Pose2 pose;  ///< world frame: sensor origin and axis
  double fov = 0, range_min = 0, range_max = 0;
  std::optional<double> range;  ///< mm; empty: no echo, dead or stale
  std::string status;           ///< echo, clear, dead, stale
  double age_ms = 0;
};

struct SafetyInfo {
  bool protection = false;  ///< sonars configured and reporting
  SafetyMode mode = SafetyMode::kClear;
  double speed_limit = 0;  ///< mm/s the way ahead allows (the scene's limit when clear)
  std::string reason;      ///< what limits or blocks
  std::vector<SonarState> sonars;
  std::vector<Vec2> detected;             ///< world points of the obstacle layer
  std::vector<Vec2> protective, warning;  ///< world polygons; empty at rest
  int protective_stops = 0, slowdowns = 0, replans = 0;
  double blocked_s = 0;  ///< s spent stopped for obstacles (time lost, at rest)
};

struct ServiceState {
  double t = 0;  ///< service time, s
  Mode mode = Mode::kIdle;
  Pose2 pose;                          ///< estimate (world frame)
  Twist2 velocity;                     ///< estimate, world frame
  Pose2 reference;                     ///< where the vehicle should be now
  std::optional<MissionInfo> mission;  ///< current or last mission
  std::vector<Vec2> path;              ///< the current path (planned polyline)
  std::vector<Vec2> trajectory;        ///< the current reference's geometry, sampled
  FirmwareInfo firmware;
  TrackerInfo tracker;
  std::vector<ServiceError> errors;  ///< active faults (cleared by unlock)
  std::vector<ServiceEvent> events;  ///< the most recent ones, oldest first
  std::optional<Pose2> truth;        ///< simulation only: for tests and the console
  double tracking_error_mm = 0;      ///< |estimate - reference|
  double speed = 0;                  ///< mm/s, |reference velocity| while moving
  /// The operator's virtual obstacles (planned around like the scene's); shared,
  /// because the set changes rarely and the state is copied every tick.
  std::shared_ptr<const std::vector<Obstacle>> virtual_obstacles;
  /// The vehicle is commanded to move (a front end's "driving" flag): false at rest, and while
  /// held at rest by the obstacle protection or a pause.
  bool driving = false;
  SafetyInfo safety;
};

}  // namespace mecanum::service
