#pragma once
// The estimated pose over the last second: a sonar reading is placed with the
// pose of the moment it was taken (up to a few hundred ms ago), which the
// estimator, predicting forward only, cannot give. Bounded ring of samples,
// linear interpolation between them, clamped at both ends.

#include <cstddef>
#include <deque>

#include "core/pose2.hpp"

namespace mecanum::safety {

class PoseHistory {
 public:
  explicit PoseHistory(double span_s = 1.0, std::size_t max_samples = 256)
      : span_(span_s), max_(max_samples) {}
  /// Samples in increasing time; an older or equal time replaces nothing.
  void add(double t, const Pose2& pose);
  /// The pose at t: interpolated, the oldest before the first sample, the
  /// newest after the last; identity when empty.
  [[nodiscard]] Pose2 at(double t) const;
  [[nodiscard]] bool empty() const { return samples_.empty(); }

 private:
  struct Sample {
    double t;
    Pose2 pose;
  };
  double span_;
  std::size_t max_;
  std::deque<Sample> samples_;
};

}  // namespace mecanum::safety
