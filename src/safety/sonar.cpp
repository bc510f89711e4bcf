#include "safety/sonar.hpp"

#include <cmath>

#include "core/angle.hpp"

namespace mecanum::safety {

const char* sonar_status_name(SonarStatus s) {
  switch (s) {
    case SonarStatus::kEcho:
      return "echo";
    case SonarStatus::kClear:
      return "clear";
    case SonarStatus::kDead:
      return "dead";
    case SonarStatus::kStale:
      return "stale";
  }
  return "stale";
}

bool in_cone(const Pose2& sensor, double fov, double range, Vec2 p) {
  const Vec2 d = p - sensor.position();
  const double r = d.norm();
  if (r > range) return false;
  if (r < 1e-9) return true;
  // The arc's own edge points lie exactly at the half angle: rounding must not
  // put them outside (a no-echo reading left them standing).
  return std::abs(angle_diff(d.angle(), sensor.phi)) <= 0.5 * fov + 1e-9;
}

const SonarView* responsible_sonar(const std::vector<SonarView>& sonars, double travel) {
  const SonarView* nearest = nullptr;
  for (const SonarView& s : sonars)
    if (!nearest || std::abs(angle_diff(travel, s.mount.mount.phi)) <
                        std::abs(angle_diff(travel, nearest->mount.mount.phi)))
      nearest = &s;
  return nearest;
}

}  // namespace mecanum::safety
