#include "service/state.hpp"

namespace mecanum::service {

const char* mode_name(Mode m) {
  switch (m) {
    case Mode::kIdle:
      return "idle";
    case Mode::kMoving:
      return "moving";
    case Mode::kPaused:
      return "paused";
    case Mode::kStopping:
      return "stopping";
    case Mode::kFault:
      return "fault";
    case Mode::kEstop:
      return "estop";
  }
  return "?";
}

const char* mission_status_name(MissionStatus s) {
  switch (s) {
    case MissionStatus::kPlanning:
      return "planning";
    case MissionStatus::kActive:
      return "active";
    case MissionStatus::kPaused:
      return "paused";
    case MissionStatus::kReached:
      return "reached";
    case MissionStatus::kCancelled:
      return "cancelled";
    case MissionStatus::kFailed:
      return "failed";
  }
  return "?";
}

const char* fault_code_name(FaultCode c) {
  switch (c) {
    case FaultCode::kPoseLost:
      return "pose_lost";
    case FaultCode::kTrackerDisagreement:
      return "tracker_disagreement";
    case FaultCode::kTrackerGarbage:
      return "tracker_garbage";
    case FaultCode::kLinkSilent:
      return "link_silent";
    case FaultCode::kLinkRejected:
      return "link_rejected";
    case FaultCode::kFirmwareAlarm:
      return "firmware_alarm";
    case FaultCode::kFirmwareTimeout:
      return "firmware_timeout";
    case FaultCode::kFirmwareReboot:
      return "firmware_reboot";
    case FaultCode::kLinkGarbage:
      return "link_garbage";
    case FaultCode::kLinkDisconnected:
      return "link_disconnected";
    case FaultCode::kDeviation:
      return "deviation";
    case FaultCode::kNotSettled:
      return "not_settled";
    case FaultCode::kPlanning:
      return "planning";
    case FaultCode::kEstop:
      return "estop";
  }
  return "?";
}

const char* safety_mode_name(SafetyMode m) {
  switch (m) {
    case SafetyMode::kClear:
      return "clear";
    case SafetyMode::kSlow:
      return "slow";
    case SafetyMode::kProtectiveStop:
      return "protective_stop";
    case SafetyMode::kBlocked:
      return "blocked";
  }
  return "clear";
}

}  // namespace mecanum::service
