#include "safety/pose_history.hpp"

#include <algorithm>

#include "core/angle.hpp"

namespace mecanum::safety {

void PoseHistory::add(double t, const Pose2& pose) {
  if (!samples_.empty() && t <= samples_.back().t) return;
  samples_.push_back({t, pose});
  while (samples_.size() > max_ || (samples_.size() > 2 && t - samples_.front().t > span_))
    samples_.pop_front();
}

Pose2 PoseHistory::at(double t) const {
  if (samples_.empty()) return {};
  if (t <= samples_.front().t) return samples_.front().pose;
  if (t >= samples_.back().t) return samples_.back().pose;
  const auto hi = std::lower_bound(samples_.begin(), samples_.end(), t,
                                   [](const Sample& s, double x) { return s.t < x; });
  const auto lo = hi - 1;
  const double f = (t - lo->t) / (hi->t - lo->t);
  const Pose2& a = lo->pose;
  const Pose2& b = hi->pose;
  return {a.x + f * (b.x - a.x), a.y + f * (b.y - a.y), a.phi + f * angle_diff(b.phi, a.phi)};
}

}  // namespace mecanum::safety
