#pragma once
// Odometry from the encoder counts (the status report's C field), integrated on
// the host. Why not the report's own O field: it gives the heading in whole
// milliradians (three decimals), half of docking's 0.002 rad tolerance, so a
// move's rotation or a roll-out below 1 mrad is invisible in it; one count is
// 0.1 mm of wheel travel, about 0.09 mrad of heading. Pure: no time, no I/O.

#include <array>
#include <cstdint>
#include <optional>

#include "core/pose2.hpp"
#include "kinematics/mecanum.hpp"

namespace mecanum {

class CountOdometry {
 public:
  explicit CountOdometry(const MecanumConfig& kinematics) : kinematics_(kinematics) {}

  /// A report's cumulative counts and its O pose: the pose of the counts,
  /// continued from the last report. The first report, and counts that jump
  /// implausibly (a firmware reset, more than a metre of travel between
  /// reports), start again from the report's O pose.
  Pose2 update(const std::array<std::int64_t, 4>& counts, const Pose2& reported);

 private:
  MecanumConfig kinematics_;
  std::optional<std::array<std::int64_t, 4>> counts_;
  Pose2 pose_{};
};

}  // namespace mecanum
