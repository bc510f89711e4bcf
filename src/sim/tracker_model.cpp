#include "sim/tracker_model.hpp"

#include <cmath>

#include "core/angle.hpp"

namespace mecanum::sim {

TrackerModel::TrackerModel(const TrackerNoise& noise, const MarkerMount& mount, std::uint64_t seed)
    : noise_(noise), mount_(mount), rng_(seed) {}

void TrackerModel::observe(double t, const Pose2& vehicle) {
  const double period = 1.0 / noise_.rate_hz;
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int guard = 0; t + 1e-12 >= next_capture_ && guard < 1000; ++guard) {
    TrackerSample s;
    s.t_capture = next_capture_;
    s.t_available = next_capture_ + noise_.latency_s;
    const Pose2 body = body_pose_from_vehicle(mount_, vehicle);
    // Draw every random number every time, so the sequence (and so a run) does
    // not depend on which branch was taken before.
    const double nx = n(rng_), ny = n(rng_), nphi = n(rng_);
    const double drop = u(rng_), out = u(rng_), dir = u(rng_) * kTwoPi, size = u(rng_);
    s.found = drop >= noise_.dropout;
    s.body = {body.x + noise_.sigma_position * nx, body.y + noise_.sigma_position * ny,
              wrap_angle(body.phi + noise_.sigma_heading * nphi)};
    if (s.found && out < noise_.outlier) {
      const double jump = noise_.outlier_min + size * (noise_.outlier_max - noise_.outlier_min);
      s.body.x += jump * std::cos(dir);
      s.body.y += jump * std::sin(dir);
      s.outlier = true;
    }
    if (s.found && s.t_capture >= offset_from_ && s.t_capture < offset_to_) {
      s.body.x += offset_.x;
      s.body.y += offset_.y;
      s.outlier = true;
    }
    pending_.push_back(s);
    next_capture_ += period;
  }
  while (!pending_.empty() && pending_.front().t_available <= t + 1e-12) {
    delivered_ = pending_.front();
    pending_.pop_front();
  }
}

std::optional<TrackerSample> TrackerModel::latest(double t) const {
  if (delivered_ && delivered_->t_available <= t + 1e-12) return delivered_;
  return std::nullopt;
}

}  // namespace mecanum::sim
