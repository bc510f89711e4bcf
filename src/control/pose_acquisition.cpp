#include "control/pose_acquisition.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <fmt/format.h>

#include "core/angle.hpp"

namespace mecanum {

const char* acquisition_status_name(AcquisitionStatus s) {
  switch (s) {
    case AcquisitionStatus::kReady:
      return "ready";
    case AcquisitionStatus::kTooFew:
      return "too few samples";
    case AcquisitionStatus::kDisagreeing:
      return "samples disagree";
    case AcquisitionStatus::kStale:
      return "samples stale";
  }
  return "?";
}

PoseAcquisition::PoseAcquisition(const PoseAcquisitionConfig& cfg) : cfg_(cfg) {
  // Nonsense settings would make "ready" meaningless: keep them usable.
  cfg_.required = std::max(cfg_.required, 1);
  cfg_.capacity = std::max<std::size_t>(cfg_.capacity, static_cast<std::size_t>(cfg_.required));
}

bool PoseAcquisition::add(double t, const Pose2& p) {
  if (!std::isfinite(t) || !std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.phi))
    return false;
  if (!samples_.empty() && t < samples_.back().t) return false;
  samples_.push_back({t, {p.x, p.y, wrap_angle(p.phi)}});
  while (samples_.size() > cfg_.capacity || samples_.front().t < t - cfg_.window)
    samples_.pop_front();
  return true;
}

namespace {

double median(std::vector<double> v) {
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m), v.end());
  if (v.size() % 2) return v[m];
  const double hi = v[m];
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m)));
}

}  // namespace

Acquisition PoseAcquisition::result(double now) const {
  Acquisition a;
  a.considered = static_cast<int>(samples_.size());
  if (samples_.empty()) {
    a.message = fmt::format("no tracker sample yet (need {} that agree)", cfg_.required);
    return a;
  }
  const double age = now - samples_.back().t;
  if (age > cfg_.max_age) {
    a.status = AcquisitionStatus::kStale;
    a.message = fmt::format("the newest tracker sample is {:.0f} ms old (limit {:.0f} ms)",
                            1e3 * age, 1e3 * cfg_.max_age);
    return a;
  }
  // Headings relative to one sample, so the median does not straddle +-pi.
  const double ref = samples_.back().pose.phi;
  std::vector<double> xs, ys, dphis;
  for (const Sample& s : samples_) {
    xs.push_back(s.pose.x);
    ys.push_back(s.pose.y);
    dphis.push_back(angle_diff(s.pose.phi, ref));
  }
  const Vec2 centre{median(xs), median(ys)};
  const double dphi_centre = median(dphis);
  double sx = 0, sy = 0, sphi = 0, t_newest = 0;
  std::vector<const Sample*> agreeing;
  for (std::size_t i = 0; i < samples_.size(); ++i) {
    const Sample& s = samples_[i];
    if ((s.pose.position() - centre).norm() <= cfg_.position_tolerance &&
        std::abs(dphis[i] - dphi_centre) <= cfg_.heading_tolerance) {
      agreeing.push_back(&s);
      sx += s.pose.x, sy += s.pose.y, sphi += dphis[i];
      t_newest = s.t;
    }
  }
  a.agreeing = static_cast<int>(agreeing.size());
  if (a.considered < cfg_.required) {
    a.message = fmt::format("{} tracker sample(s) in the last {:.0f} ms, need {} that agree",
                            a.considered, 1e3 * cfg_.window, cfg_.required);
    return a;
  }
  if (a.agreeing < cfg_.required || 2 * a.agreeing <= a.considered) {
    a.status = AcquisitionStatus::kDisagreeing;
    a.message = fmt::format(
        "only {} of {} tracker samples agree within {:.0f} mm / {:.3f} rad (need {} and a "
        "majority): reflections, or the vehicle moves",
        a.agreeing, a.considered, cfg_.position_tolerance, cfg_.heading_tolerance, cfg_.required);
    return a;
  }
  const double n = static_cast<double>(agreeing.size());
  a.pose = {sx / n, sy / n, wrap_angle(ref + sphi / n)};
  a.t = t_newest;
  for (const Sample* s : agreeing)
    a.spread = std::max(a.spread, (s->pose.position() - a.pose.position()).norm());
  a.status = AcquisitionStatus::kReady;
  a.message = fmt::format("{} of {} tracker samples agree within {:.1f} mm", a.agreeing,
                          a.considered, a.spread);
  return a;
}

}  // namespace mecanum
