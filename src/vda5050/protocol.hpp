#pragma once
// VDA 5050 vocabulary per version (2.1 and 3.0) and the one place where the
// protocol's units and frames meet ours: VDA 5050 speaks metres, radians and
// seconds on a map frame; the service speaks millimetres on the tracker's
// world frame. The map frame *is* the world frame (same origin and axes), so
// only the length unit changes — and the velocity, which VDA 5050 reports in
// the vehicle's own frame.

#include <string>

#include "core/pose2.hpp"
#include "core/twist2.hpp"

namespace mecanum::vda5050 {

enum class Version { k2_1, k3_0 };

/// Length: metres (VDA 5050) -> millimetres (service).
inline double mm_from_m(double m) {
  return m * 1000.0;
}
/// Length: millimetres (service) -> metres (VDA 5050).
inline double m_from_mm(double mm) {
  return mm / 1000.0;
}
/// A map pose (m, rad) as a world pose (mm, rad).
inline Pose2 world_from_map(double x_m, double y_m, double theta) {
  return {mm_from_m(x_m), mm_from_m(y_m), theta};
}
/// A world-frame twist (mm/s) as VDA 5050's vehicle-frame velocity (m/s, rad/s).
Twist2 vehicle_velocity_m(const Pose2& pose, const Twist2& world_mm);

/// The strings that differ between the versions.
struct Vocabulary {
  const char* version;         ///< "version" field of every message
  const char* major;           ///< topic level: "v2" / "v3"
  const char* interface_name;  ///< default first topic level
  const char* connection_broken;
  const char* position_key;   ///< agvPosition / mobileRobotPosition
  const char* init_position;  ///< initPosition / initializePosition
  // errorType values
  const char* validation;       ///< the message does not follow the schema
  const char* invalid_order;    ///< the graph or a field is inconsistent
  const char* outdated_update;  ///< orderUpdateId lower than the current one
  const char* update_rejected;  ///< an update that does not stitch, or a new order while busy
  const char* unreachable;      ///< a node the vehicle cannot reach
  const char* unknown_map;      ///< mapId not ours
  const char* unsupported;      ///< an action or parameter the vehicle cannot do
  const char* no_order_to_cancel;
  const char* fault;  ///< a vehicle fault (the engine's code goes into the description)
  const char* localization;
};

const Vocabulary& vocabulary(Version v);

}  // namespace mecanum::vda5050
