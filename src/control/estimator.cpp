#include "control/estimator.hpp"

#include <algorithm>
#include <cmath>

#include "core/angle.hpp"
#include "core/frames.hpp"

namespace mecanum {

void Estimator::push(double t, const Pose2& pose, const Twist2& body) {
  history_.push_back({t, pose, body});
  while (history_.size() > 2 && history_.front().t < t - cfg_.history) history_.pop_front();
}

Pose2 Estimator::predict(double t) const {
  if (history_.empty()) return {};
  // Latest entry not after t (or the first one), then along its command.
  auto it = std::upper_bound(history_.begin(), history_.end(), t,
                             [](double x, const Entry& e) { return x < e.t; });
  const Entry& e = it == history_.begin() ? history_.front() : *(it - 1);
  return integrate(e.pose, e.body, std::max(0.0, t - e.t));
}

Pose2 Estimator::pose_at(double t) const {
  return predict(t);
}

void Estimator::command(double t, const Twist2& body) {
  if (history_.empty()) return;  // nothing to predict from yet
  if (t < history_.back().t) t = history_.back().t;
  push(t, predict(t), body);
}

Estimator::Update Estimator::measurement(double tc, const Pose2& meas) {
  if (history_.empty()) {
    push(tc, meas, {});
    last_accepted_ = tc;
    ++accepted_;
    return Update::kInitialised;
  }
  if (tc < history_.front().t) return Update::kStale;  // older than the history: ignore
  const Pose2 then = predict(tc);
  const Vec2 innovation = meas.position() - then.position();
  const double dphi = angle_diff(meas.phi, then.phi);
  // What the vehicle could have done that the commands do not explain.
  const double dt = std::max(0.0, tc - last_accepted_);
  const double span = std::min(dt, cfg_.bridge_time * 2);
  const double gate =
      cfg_.gate_margin + 0.5 * cfg_.max_accel * span * span + 0.1 * cfg_.max_speed * span;
  const bool plausible =
      innovation.norm() <= gate && std::abs(dphi) <= cfg_.gate_heading + 2.0 * span;
  Update result = Update::kAccepted;
  double k = cfg_.gain;
  if (!plausible) {
    ++rejected_;
    if (++rejections_in_row_ < cfg_.resync_after) return Update::kRejected;
    k = 1.0;  // the tracker has disagreed for long enough: believe it
    result = Update::kResynced;
  }
  rejections_in_row_ = 0;
  ++accepted_;
  last_accepted_ = tc;
  // Correct the estimate at the capture time, then replay the commands since
  // then on the corrected pose (rigid shift and rotation of the later history).
  const Pose2 corrected{then.x + k * innovation.x, then.y + k * innovation.y, then.phi + k * dphi};
  const Pose2 delta = compose(corrected, inverse(then));
  std::deque<Entry> later;
  while (!history_.empty() && history_.back().t > tc) {
    later.push_front(history_.back());
    history_.pop_back();
  }
  const Twist2 body_then = history_.empty() ? Twist2{} : history_.back().body;
  push(tc, corrected, body_then);
  for (Entry e : later) {
    const Pose2 moved = compose(delta, e.pose);
    push(e.t, {moved.x, moved.y, e.pose.phi + k * dphi}, e.body);
  }
  return result;
}

}  // namespace mecanum
