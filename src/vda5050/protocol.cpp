#include "vda5050/protocol.hpp"

#include <cmath>

namespace mecanum::vda5050 {

Twist2 vehicle_velocity_m(const Pose2& pose, const Twist2& world_mm) {
  const double c = std::cos(pose.phi), s = std::sin(pose.phi);
  return {m_from_mm(c * world_mm.vx + s * world_mm.vy),
          m_from_mm(-s * world_mm.vx + c * world_mm.vy), world_mm.omega};
}

const Vocabulary& vocabulary(Version v) {
  // 2.1 names its errorTypes in camelCase in the text (validationError,
  // orderError, orderUpdateError, noRouteError); 3.0 has a predefined,
  // extensible UPPER_CASE enumeration.
  static const Vocabulary v2{"2.1.0",
                             "v2",
                             "uagv",
                             "CONNECTIONBROKEN",
                             "agvPosition",
                             "initPosition",
                             "validationError",
                             "orderError",
                             "orderUpdateError",
                             "orderUpdateError",
                             "noRouteError",
                             "orderError",
                             "unsupportedActionError",
                             "noOrderToCancel",
                             "vehicleFault",
                             "localizationError"};
  static const Vocabulary v3{"3.0.0",
                             "v3",
                             "vda5050",
                             "CONNECTION_BROKEN",
                             "mobileRobotPosition",
                             "initializePosition",
                             "VALIDATION_FAILURE",
                             "INVALID_ORDER",
                             "OUTDATED_ORDER_UPDATE",
                             "INVALID_ORDER",
                             "NODE_UNREACHABLE",
                             "UNKNOWN_MAP_ID",
                             "UNSUPPORTED_PARAMETER",
                             "NO_ORDER_TO_CANCEL",
                             "VEHICLE_FAULT",
                             "LOCALIZATION_ERROR"};
  return v == Version::k2_1 ? v2 : v3;
}

}  // namespace mecanum::vda5050
