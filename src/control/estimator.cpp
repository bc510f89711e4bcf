#include "control/estimator.hpp"

#include <algorithm>
#include <cmath>

#include "core/angle.hpp"
#include "core/frames.hpp"

namespace mecanum {

namespace {

/// Bound on the history's length whatever the callers' event rates.
constexpr std::size_t kMaxEntries = 4096;

bool finite(const Pose2& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.phi);
}

/// A correction is a rigid motion of the plane: rotate by phi about the
/// origin, then shift by (x, y). Headings are not wrapped, so that a history
/// keeps its continuous heading.
Pose2 apply(const Pose2& c, const Pose2& p) {
  const Vec2 q = rotate(p.position(), c.phi) + c.position();
  return {q.x, q.y, p.phi + c.phi};
}

/// The correction that moves `from` onto `to`.
Pose2 correction_between(const Pose2& from, const Pose2& to) {
  const double phi = to.phi - from.phi;
  const Vec2 t = to.position() - rotate(from.position(), phi);
  return {t.x, t.y, phi};
}

/// `second` after `first`.
Pose2 chain(const Pose2& second, const Pose2& first) {
  const Vec2 t = rotate(first.position(), second.phi) + second.position();
  return {t.x, t.y, first.phi + second.phi};
}

/// The constant body twist that moves the vehicle by `rel` (vehicle frame) in dt.
Twist2 twist_for(const Pose2& rel, double dt) {
  const double omega = rel.phi / dt;
  if (std::abs(rel.phi) < 1e-9) return {rel.x / dt, rel.y / dt, omega};
  // Inverts the arc of frames.hpp's integrate(): d = [s -c; c s] v.
  const double s = std::sin(rel.phi) / omega, c = (1.0 - std::cos(rel.phi)) / omega;
  const double det = s * s + c * c;
  return {(s * rel.x + c * rel.y) / det, (-c * rel.x + s * rel.y) / det, omega};
}

}  // namespace

const char* estimator_status_name(EstimatorStatus s) {
  switch (s) {
    case EstimatorStatus::kUninitialised:
      return "no pose yet";
    case EstimatorStatus::kTracking:
      return "tracking";
    case EstimatorStatus::kBridging:
      return "bridging on the wheels";
    case EstimatorStatus::kLost:
      return "pose lost";
    case EstimatorStatus::kDisagreement:
      return "tracker and wheels disagree";
  }
  return "?";
}

Pose2 Estimator::Cluster::mean() const {
  if (count == 0) return {};
  const double n = count;
  return {sum.x / n, sum.y / n, sum.phi / n};
}

bool Estimator::Cluster::add(double t, const Pose2& off, double tol_pos, double tol_phi) {
  const auto start = [&] {
    *this = {};
    count = 1;
    t_first = t_last = t;
    first = sum = off;
  };
  if (count == 0) {
    start();
    return true;
  }
  const Pose2 m = mean();
  const bool near = (off.position() - m.position()).norm() <= tol_pos &&
                    std::abs(off.phi - m.phi) <= tol_phi &&
                    (m.position() - first.position()).norm() <= tol_pos;
  if (near) {
    ++count;
    sum = {sum.x + off.x, sum.y + off.y, sum.phi + off.phi};
    t_last = std::max(t_last, t);
    return true;
  }
  // A few strays (a random reflection amid a displaced vehicle's samples)
  // leave the cluster alone; many mean the offset itself changes.
  if (++strays > std::max(3, count / 10)) start();
  return false;
}

void Estimator::prune() {
  while (history_.size() > 2 && history_.front().t < history_.back().t - cfg_.history)
    history_.pop_front();
  while (history_.size() > kMaxEntries) history_.pop_front();
}

Pose2 Estimator::predict(double t) const {
  if (history_.empty()) return {};
  // Latest entry not after t (or the first one), then along its motion.
  auto it = std::upper_bound(history_.begin(), history_.end(), t,
                             [](double x, const Entry& e) { return x < e.t; });
  const Entry& e = it == history_.begin() ? history_.front() : *(it - 1);
  return integrate(e.pose, e.body, std::max(0.0, t - e.t));
}

std::size_t Estimator::split(double t) {
  auto it = std::upper_bound(history_.begin(), history_.end(), t,
                             [](double x, const Entry& e) { return x < e.t; });
  const std::size_t i =
      it == history_.begin() ? 0 : static_cast<std::size_t>(it - 1 - history_.begin());
  const Entry& e = history_[i];
  if (t <= e.t) return i;  // at an entry (or before the first: callers check)
  history_.insert(history_.begin() + static_cast<std::ptrdiff_t>(i + 1),
                  Entry{t, integrate(e.pose, e.body, t - e.t), e.body, {}});
  return i + 1;
}

void Estimator::replay(std::size_t i) {
  for (std::size_t j = i + 1; j < history_.size(); ++j) {
    const Entry& prev = history_[j - 1];
    history_[j].pose =
        apply(history_[j].correction, integrate(prev.pose, prev.body, history_[j].t - prev.t));
  }
}

void Estimator::correct(std::size_t i, const Pose2& corrected) {
  Entry& e = history_[i];
  e.correction = chain(correction_between(e.pose, corrected), e.correction);
  e.pose = corrected;
  replay(i);
}

Pose2 Estimator::pose_at(double t) const {
  return predict(t);
}

void Estimator::initialise(double t, const Pose2& pose) {
  history_.clear();
  history_.push_back({t, pose, {}, {}});
  last_accepted_ = last_judged_ = t;
  last_rejected_ = -1e300;
  rejections_in_row_ = 0;
  cluster_ = {};
}

void Estimator::command(double t, const Twist2& body) {
  if (history_.empty()) return;  // nothing to predict from yet
  if (!std::isfinite(t) || !std::isfinite(body.vx) || !std::isfinite(body.vy) ||
      !std::isfinite(body.omega))
    return;
  if (t < history_.back().t) t = history_.back().t;
  history_[split(t)].body = body;
  prune();
}

void Estimator::odometry(double t, const Pose2& odom) {
  if (!std::isfinite(t) || !finite(odom)) return;
  if (last_odometry_ && t <= last_odometry_->first) return;  // repeated or out of order
  const auto prev = last_odometry_;
  last_odometry_ = {t, odom};
  if (!prev || history_.empty()) return;
  const double t0 = prev->first;
  // After a long silence the interval's motion is only known as a whole;
  // before the history it cannot be placed: then the reading only anchors.
  if (t - t0 > cfg_.max_odometry_gap || t0 < history_.front().t) return;
  const Pose2 rel = compose(inverse(prev->second), odom);
  // Faster than the vehicle can go: the odometry restarted (firmware reset,
  // counter wrap), not a motion. Only re-anchor.
  if (rel.position().norm() > 2.0 * cfg_.max_speed * (t - t0) + 1.0 ||
      std::abs(rel.phi) > cfg_.max_turn_rate * (t - t0) + 0.01)
    return;
  const Twist2 wheels = twist_for(rel, t - t0);
  const std::size_t i0 = split(t0);
  const std::size_t i1 = split(t);
  for (std::size_t j = i0; j < i1; ++j) history_[j].body = wheels;
  replay(i0);
  prune();
}

Estimator::Update Estimator::measurement(double tc, const Pose2& meas) {
  if (!std::isfinite(tc) || !finite(meas)) return Update::kInvalid;
  if (history_.empty()) {
    initialise(tc, meas);
    ++accepted_;
    return Update::kInitialised;
  }
  if (tc < history_.front().t) return Update::kStale;  // older than the history: ignore
  const Pose2 then = predict(tc);
  const Vec2 innovation = meas.position() - then.position();
  const double dphi = angle_diff(meas.phi, then.phi);
  // What the vehicle could have done that the wheels do not explain, since
  // the tracker last said anything. Rejected samples count as something:
  // otherwise the gate would widen during a long reflection until it let the
  // reflection in.
  const double span = std::clamp(tc - last_judged_, 0.0, cfg_.bridge_time * 2);
  last_judged_ = std::max(last_judged_, tc);
  const double gate =
      cfg_.gate_margin + 0.5 * cfg_.max_accel * span * span + 0.1 * cfg_.max_speed * span;
  const bool plausible =
      innovation.norm() <= gate && std::abs(dphi) <= cfg_.gate_heading + 2.0 * span;
  if (plausible) {
    rejections_in_row_ = 0;
    cluster_ = {};
    ++accepted_;
    last_accepted_ = std::max(last_accepted_, tc);
    // Correct the estimate at the capture time; the later history follows.
    const double k = cfg_.gain;
    correct(split(tc), {then.x + k * innovation.x, then.y + k * innovation.y, then.phi + k * dphi});
    prune();
    return Update::kAccepted;
  }
  ++rejected_;
  if (rejections_in_row_++ == 0) first_rejected_ = tc;
  last_rejected_ = std::max(last_rejected_, tc);
  const bool joined = cluster_.add(tc, {innovation.x, innovation.y, dphi}, cfg_.cluster_position,
                                   cfg_.cluster_heading);
  if (!joined || cluster_.count < cfg_.resync_after ||
      cluster_.t_last - cluster_.t_first < cfg_.resync_time)
    return Update::kRejected;
  // The same offset from the wheels' motion for longer than reflections last:
  // most likely the vehicle was moved and the tracker is right. Take the
  // cluster's mean offset, not the last sample's.
  const Pose2 off = cluster_.mean();
  cluster_ = {};
  rejections_in_row_ = 0;
  ++accepted_;
  ++resyncs_;
  last_accepted_ = std::max(last_accepted_, tc);
  correct(split(tc), {then.x + off.x, then.y + off.y, then.phi + off.phi});
  prune();
  return Update::kResynced;
}

EstimatorStatus Estimator::status(double t) const {
  if (!initialised()) return EstimatorStatus::kUninitialised;
  if (t - last_accepted_ <= cfg_.bridge_time)
    return rejections_in_row_ > 0 ? EstimatorStatus::kBridging : EstimatorStatus::kTracking;
  // "Keeps reporting": the rejected samples are recent and have gone on for a
  // while. A lone reflection just before the camera lost the vehicle is a
  // lost pose, not a disagreement.
  if (rejections_in_row_ > 0 && t - last_rejected_ <= cfg_.bridge_time &&
      last_rejected_ - first_rejected_ >= 0.5 * cfg_.bridge_time)
    return EstimatorStatus::kDisagreement;
  return EstimatorStatus::kLost;
}

std::optional<Pose2> Estimator::disagreement() const {
  if (rejections_in_row_ == 0 || cluster_.count == 0) return std::nullopt;
  return cluster_.mean();
}

}  // namespace mecanum
