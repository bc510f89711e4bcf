#pragma once
// The sonars as the host sees them: where each one is mounted, what its newest
// reading says, and the geometry of its cone. Pure value types.
//
// SonarMount mirrors the scene's (SONAR-INTERFACES section 3) and
// SonarReading the parsed status report's (section 1) until those branches
// are merged; the safety code only needs these fields.

#include <cstdint>
#include <optional>
#include <vector>

#include "core/pose2.hpp"

namespace mecanum::safety {

struct SonarMount {
  std::uint8_t address = 0x11;
  Pose2 mount;              ///< vehicle frame: sensor origin and axis (mm, rad)
  double fov = 0.5236;      ///< rad, full opening angle of the cone (30 deg)
  double range_min = 40;    ///< mm
  double range_max = 3000;  ///< mm
};

/// The kit's four sensors (DIGEST section 1): right, front, left, back.
std::vector<SonarMount> kit_sonars();

struct SonarReading {
  enum class Kind { kRange, kNoEcho, kDead };
  Kind kind = Kind::kDead;
  double range_mm = 0;  ///< kRange only
  double age_s = 0;     ///< s since the reading was taken (when it arrived at the host)
};

/// What one sensor tells the safety layer now.
enum class SonarStatus {
  kEcho,   ///< a recent reading with an echo
  kClear,  ///< a recent reading without an echo: nothing within range_max
  kDead,   ///< the firmware reports the sensor as not answering
  kStale,  ///< no reading for longer than three cycles (or never): fail safe
};
const char* sonar_status_name(SonarStatus s);

/// One sensor's view, in the world frame, for the state and the fields.
struct SonarView {
  SonarMount mount;
  Pose2 pose;  ///< world frame: sensor origin and axis, at the newest estimate
  SonarStatus status = SonarStatus::kStale;
  std::optional<double> range;  ///< mm, kEcho only
  double age_s = 0;             ///< s since the newest reading was taken (at the host's now)
  [[nodiscard]] bool sees() const {
    return status == SonarStatus::kEcho || status == SonarStatus::kClear;
  }
};

/// p lies inside the cone of a sensor at world pose `sensor` (full angle fov)
/// no farther than `range` from its origin.
bool in_cone(const Pose2& sensor, double fov, double range, Vec2 p);

}  // namespace mecanum::safety
