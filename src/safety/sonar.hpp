#pragma once
// The sonars as the host sees them: where each one is mounted, what its newest
// reading says, and the geometry of its cone. Pure value types.
//
// The mounts are the scene's (planning/scene.hpp); SonarReading mirrors the
// parsed status report's (io/vehicle_reply.hpp) so that this library needs
// no protocol code.

#include <cstdint>
#include <optional>
#include <vector>

#include "core/pose2.hpp"
#include "planning/scene.hpp"

namespace mecanum::safety {

using mecanum::SonarMount;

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
  /// It answered at least once, or has not four stale times after the first report:
  /// a sensor not heard from yet just after start-up (the firmware reports it as dead
  /// until its first ping) does not see, but has not failed.
  bool reported = false;
  [[nodiscard]] bool sees() const {
    return status == SonarStatus::kEcho || status == SonarStatus::kClear;
  }
  /// It does not see and has failed (not one still to report after start-up).
  [[nodiscard]] bool failed() const { return reported && !sees(); }
  /// Not heard from yet after start-up (never sees meanwhile): within a round, or
  /// counted as failed four stale times after the first report.
  [[nodiscard]] bool awaited() const { return !reported; }
};

/// p lies inside the cone of a sensor at world pose `sensor` (full angle fov)
/// no farther than `range` from its origin.
bool in_cone(const Pose2& sensor, double fov, double range, Vec2 p);

/// The sonar responsible for the direction of travel `travel` (vehicle frame,
/// rad): the one whose axis is nearest to it; nullptr without sonars. When it
/// does not see, that direction is blocked (fail safe).
const SonarView* responsible_sonar(const std::vector<SonarView>& sonars, double travel);

}  // namespace mecanum::safety
