#include "safety/sonar.hpp"

#include <cmath>
#include <numbers>

#include "core/angle.hpp"

namespace mecanum::safety {

std::vector<SonarMount> kit_sonars() {
  constexpr double kHalfPi = std::numbers::pi / 2;
  return {{0x11, {0, -180, -kHalfPi}},
          {0x12, {200, 0, 0}},
          {0x13, {0, 180, kHalfPi}},
          {0x14, {-200, 0, std::numbers::pi}}};
}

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
  return std::abs(angle_diff(d.angle(), sensor.phi)) <= 0.5 * fov;
}

}  // namespace mecanum::safety
