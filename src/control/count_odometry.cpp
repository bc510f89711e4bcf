#include "control/count_odometry.hpp"

#include <cmath>

#include "core/frames.hpp"
#include "core/units.hpp"

namespace mecanum {

Pose2 CountOdometry::update(const std::array<std::int64_t, 4>& counts, const Pose2& reported) {
  const double mm_per_count = kPi * kinematics_.wheel_diameter / kinematics_.counts_per_rev;
  WheelSpeeds travel{};
  bool plausible = counts_.has_value();
  for (std::size_t i = 0; plausible && i < 4; ++i) {
    travel[i] = static_cast<double>(counts[i] - (*counts_)[i]) * mm_per_count;
    plausible = std::abs(travel[i]) <= 1000.0;
  }
  counts_ = counts;
  // The travel of one report period as a twist over 1 s: integrate() moves
  // along the arc the four wheels describe (least squares over them).
  pose_ = plausible ? integrate(pose_, forward_kinematics(kinematics_, travel), 1.0) : reported;
  return pose_;
}

}  // namespace mecanum
