#include "control/docking.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/angle.hpp"
#include "core/frames.hpp"

namespace mecanum {
namespace {

/// Without odometry (a legacy firmware, no telemetry) rest is assumed this long after a move.
constexpr double kBlindSettle = 0.3;
constexpr std::size_t kMaxOdometry = 200;

bool finite(const Pose2& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.phi);
}

double median(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

/// Median and robust standard deviation (1.4826 MAD, at least `floor`).
std::pair<double, double> robust_centre(const std::vector<double>& v, double floor) {
  const double m = median(v);
  std::vector<double> dev(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) dev[i] = std::abs(v[i] - m);
  return {m, std::max(floor, 1.4826 * median(dev))};
}

/// Samples (beyond `have`) after which the bound |err| + z * se of one
/// criterion is inside `tol`, se fusing a prior of variance `prior_var` with
/// samples of variance `sample_var`; infinite when the error alone is not inside.
double samples_needed(double err, double z, double tol, double prior_var, double sample_var,
                      double have) {
  if (err >= tol) return HUGE_VAL;
  const double target_var = std::pow((tol - err) / z, 2);
  return std::max(0.0, sample_var * (1.0 / target_var - 1.0 / prior_var) - have);
}

/// The quantile of Student's t with `dof` degrees of freedom whose normal
/// quantile is z (Cornish-Fisher: within 0.01 of the tables from 10 dof on).
double student_t(double z, double dof) {
  const double z3 = z * z * z, z5 = z3 * z * z;
  return z + (z3 + z) / (4.0 * dof) + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * dof * dof);
}

/// The mean of |e| for a normal e of unit variance, and of |e| for a 2-D one.
constexpr double kMeanNorm1 = 0.7979, kMeanNorm2 = 1.2533;

/// Samples after a correction until the bound passes: the vehicle stands
/// `residual` from the goal (where the estimate was wrong), the estimate
/// starts at the goal with variance `prior_var` and moves towards the
/// residual as samples (variance `sample_var` each) outweigh it.
double samples_after_move(double residual, double z, double tol, double prior_var,
                          double sample_var) {
  for (double n = 5.0; n <= 400.0; n += 5.0) {
    const double w = 1.0 / prior_var + n / sample_var;
    if (residual * (n / sample_var) / w + z / std::sqrt(w) <= tol) return n;
  }
  return HUGE_VAL;
}

}  // namespace

const char* docking_phase_name(Docking::Phase p) {
  switch (p) {
    case Docking::Phase::kSettling:
      return "settling";
    case Docking::Phase::kAveraging:
      return "averaging";
    case Docking::Phase::kMoving:
      return "correcting";
    case Docking::Phase::kDocked:
      return "docked";
    case Docking::Phase::kTimedOut:
      return "timed_out";
  }
  return "?";
}

Docking::Docking(const DockingConfig& cfg, const Pose2& goal, double t)
    : cfg_(cfg), goal_(goal), t_start_(t), window_(t - std::max(0.0, cfg.approach)) {}

void Docking::odometry(double t, const Pose2& odom) {
  if (!std::isfinite(t) || !finite(odom)) return;
  if (!odometry_.empty() && t <= odometry_.back().t) return;
  if (odometry_.size() >= kMaxOdometry) odometry_.erase(odometry_.begin());
  odometry_.push_back({t, odom});
}

void Docking::sample(double t_capture, const Pose2& vehicle) {
  if (!std::isfinite(t_capture) || !finite(vehicle)) return;
  if (t_capture < window_ || samples_.size() >= cfg_.max_samples) return;
  samples_.push_back({t_capture, vehicle});
}

bool Docking::at_rest() const {
  // Two readings after the window opened that agree: the encoders (9.8 counts
  // per mm) saw no motion between them.
  std::size_t n = odometry_.size();
  if (n < 2 || odometry_[n - 2].t < window_) return false;
  const Pose2& a = odometry_[n - 2].pose;
  const Pose2& b = odometry_[n - 1].pose;
  return (a.position() - b.position()).norm() <= cfg_.rest_position &&
         std::abs(angle_diff(a.phi, b.phi)) <= cfg_.rest_heading;
}

std::optional<Pose2> Docking::odometry_at(double t) const {
  if (odometry_.empty() || t < odometry_.front().t) return std::nullopt;
  if (t >= odometry_.back().t) return odometry_.back().pose;
  const auto it = std::upper_bound(odometry_.begin(), odometry_.end(), t,
                                   [](double v, const Stamped& s) { return v < s.t; });
  const Stamped& b = *it;
  const Stamped& a = *(it - 1);
  const double f = (t - a.t) / (b.t - a.t);
  return Pose2{a.pose.x + f * (b.pose.x - a.pose.x), a.pose.y + f * (b.pose.y - a.pose.y),
               a.pose.phi + f * angle_diff(b.pose.phi, a.pose.phi)};
}

void Docking::update_estimate() {
  // Every sample of this window, brought to the rest pose along the odometry
  // (those that saw the vehicle still rolling out by more than the allowance
  // are left out: the wheels' account of longer motion is less exact).
  const bool blind = odometry_.empty();
  const Pose2 rest = blind ? Pose2{} : odometry_.back().pose;
  std::vector<double> axis[3];
  for (const Stamped& s : samples_) {
    Pose2 p = s.pose;
    if (!blind) {
      const auto o = odometry_at(s.t);
      if (!o) continue;
      const Pose2 rel = compose(inverse(*o), rest);
      if (rel.position().norm() > cfg_.max_compensation ||
          std::abs(rel.phi) > cfg_.max_compensation_heading)
        continue;
      p = compose(s.pose, rel);
    }
    axis[0].push_back(p.x);
    axis[1].push_back(p.y);
    axis[2].push_back(angle_diff(p.phi, goal_.phi));
  }
  const std::size_t n = axis[0].size();
  window_samples_ = n;
  if (n < 2) return;
  const double floors[3] = {cfg_.outlier_floor_position, cfg_.outlier_floor_position,
                            cfg_.outlier_floor_heading};
  std::pair<double, double> centre[3];
  for (int k = 0; k < 3; ++k) centre[k] = robust_centre(axis[k], floors[k]);
  auto inlier = [&](std::size_t i) {
    for (int k = 0; k < 3; ++k)
      if (std::abs(axis[k][i] - centre[k].first) > cfg_.outlier_sigmas * centre[k].second)
        return false;
    return true;
  };
  double sum[3] = {0, 0, 0}, sq[3] = {0, 0, 0};
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!inlier(i)) continue;
    ++kept;
    for (int k = 0; k < 3; ++k) sum[k] += axis[k][i];
  }
  est_.outliers = n - kept;
  window_samples_ = kept;
  if (kept < 2) return;
  const auto nk = static_cast<double>(kept);
  double mean[3];
  for (int k = 0; k < 3; ++k) mean[k] = sum[k] / nk;
  for (std::size_t i = 0; i < n; ++i)
    if (inlier(i))
      for (int k = 0; k < 3; ++k) sq[k] += (axis[k][i] - mean[k]) * (axis[k][i] - mean[k]);
  // The tracker's noise is the same in every rest period: its variance is
  // pooled over all of them (more degrees of freedom than one period's 20-60
  // samples, whose scatter alone came out low often enough to end docking
  // early), and what earlier periods said is rescaled to it.
  const double dof = prior_dof_ + nk - 1.0;
  for (int k = 0; k < 3; ++k) {
    window_sq_[k] = sq[k];
    // A tiny floor keeps an ideal, noiseless tracker finite.
    per_sample_var_[k] = std::max((prior_sq_[k] + sq[k]) / dof, 1e-12);
  }
  // What earlier rest periods said, carried along the wheels' motion since,
  // with an uncertainty that grows with the move.
  Axis prior[3];
  for (int k = 0; k < 3; ++k)
    prior[k] = {prior_[k].mean, prior_[k].var * per_sample_var_[k] / prior_unit_[k]};
  if (prior_odometry_ && !blind) {
    const Pose2 rel = compose(inverse(*prior_odometry_), rest);
    const Pose2 after = compose({prior[0].mean, prior[1].mean, goal_.phi + prior[2].mean}, rel);
    const double pos_var = std::pow(cfg_.move_position_error * rel.position().norm(), 2);
    const double phi_var = std::pow(cfg_.move_heading_error * std::abs(rel.phi), 2);
    prior[0] = {after.x, prior[0].var + pos_var};
    prior[1] = {after.y, prior[1].var + pos_var};
    prior[2] = {angle_diff(after.phi, goal_.phi), prior[2].var + phi_var};
  }
  for (int k = 0; k < 3; ++k) {
    const double w_prior = 1.0 / prior[k].var, w_new = nk / per_sample_var_[k];
    current_[k] = {(prior[k].mean * w_prior + mean[k] * w_new) / (w_prior + w_new),
                   1.0 / (w_prior + w_new)};
    prior_carried_[k] = prior[k];
  }
  window_dof_ = nk - 1.0;
  est_.mean = {current_[0].mean, current_[1].mean, goal_.phi + current_[2].mean};
  est_.position_se = std::sqrt(0.5 * (current_[0].var + current_[1].var));
  est_.heading_se = std::sqrt(current_[2].var);
  // The standard errors are estimated: the normal quantiles widened to Student's t.
  est_.position_bound = (est_.mean.position() - goal_.position()).norm() +
                        student_t(cfg_.position_z, dof) * est_.position_se;
  est_.heading_bound =
      std::abs(current_[2].mean) + student_t(cfg_.heading_z, dof) * est_.heading_se;
  est_.samples = prior_samples_ + kept;
}

double Docking::move_time(const Vec2& d, double dphi) const {
  const double T = std::max({cfg_.min_move_time, 2.0 * std::sqrt(d.norm() / cfg_.move_accel),
                             2.0 * std::sqrt(std::abs(dphi) / cfg_.move_alpha)});
  return 0.02 * std::ceil(T / 0.02 - 1e-9);  // whole pairs of 10 ms ticks: the sum is exact
}

double Docking::sample_rate() const {
  // The tracker's rate as this rest period saw it (100 Hz in the lab).
  if (samples_.size() < 2) return 100.0;
  const double span = samples_.back().t - samples_.front().t;
  return span > 0 ? std::clamp(static_cast<double>(samples_.size() - 1) / span, 1.0, 1000.0)
                  : 100.0;
}

void Docking::begin_move(double t) {
  const Vec2 err = goal_.position() - est_.mean.position();
  const Vec2 d = world_to_vehicle_dir(est_.mean, err);
  const double dphi = angle_diff(goal_.phi, est_.mean.phi);
  const double T = move_time(d, dphi);
  move_t0_ = t;
  move_t_ = T;
  move_peak_ = {2.0 * d.x / T, 2.0 * d.y / T, 2.0 * dphi / T};
  for (int k = 0; k < 3; ++k) {
    prior_[k] = current_[k];
    prior_sq_[k] += window_sq_[k];
    prior_unit_[k] = per_sample_var_[k];
  }
  prior_dof_ += window_dof_;
  window_dof_ = 0;
  for (double& q : window_sq_) q = 0;
  prior_samples_ = est_.samples;
  prior_odometry_ = odometry_.empty() ? std::nullopt : std::optional(odometry_.back().pose);
  ++est_.moves;
  samples_.clear();
  // Samples captured during the move count once brought to the rest pose
  // along the wheels' odometry (those of its last part, within the allowance).
  window_ = t;
  phase_ = Phase::kMoving;
}

Twist2 Docking::tick(double t) {
  if (finished()) return {};
  if (t - t_start_ > cfg_.timeout) {
    phase_ = Phase::kTimedOut;
    return {};
  }
  if (phase_ == Phase::kMoving) {
    const double tau = t - move_t0_;
    if (tau < move_t_) return move_peak_ * (1.0 - std::abs(2.0 * tau / move_t_ - 1.0));
    phase_ = Phase::kSettling;
    // From here on the wheels may still roll out; what they did before is the move's.
    window_ = t + cfg_.command_delay;
    const double keep_from = window_ - 0.2;
    std::erase_if(odometry_, [&](const Stamped& s) { return s.t < keep_from; });
    return {};
  }
  const bool blind = odometry_.empty() || odometry_.back().t < t_start_ - 1.0;
  const double blind_from = std::max(window_, t_start_) + kBlindSettle;
  const bool rest = blind ? t >= blind_from : at_rest();
  if (blind && !odometry_.empty()) odometry_.clear();
  if (!rest) {
    phase_ = Phase::kSettling;
    return {};
  }
  phase_ = Phase::kAveraging;
  if (blind) std::erase_if(samples_, [&](const Stamped& s) { return s.t < blind_from; });
  update_estimate();
  if (window_samples_ < cfg_.min_samples) return {};
  if (est_.position_bound <= cfg_.position_tolerance &&
      est_.heading_bound <= cfg_.heading_tolerance) {
    phase_ = Phase::kDocked;
    return {};
  }
  // Correct when that docks sooner than averaging on. In samples: averaging
  // on needs `stay` more for the bounds to pass where the estimate stands; a
  // move after k more samples costs k, the move itself (its duration, the
  // command's delay) and the samples after it, when the vehicle stands about
  // one standard error (of the estimate after k) from the goal and what is
  // known is carried over with the move's own error. An early move leaves a
  // larger residual (and likely another move); the best k is searched.
  const double pos_err = (est_.mean.position() - goal_.position()).norm();
  const double phi_err = std::abs(angle_diff(est_.mean.phi, goal_.phi));
  const Vec2 d = world_to_vehicle_dir(est_.mean, goal_.position() - est_.mean.position());
  const double move_var[3] = {std::pow(cfg_.move_position_error * d.norm(), 2),
                              std::pow(cfg_.move_position_error * d.norm(), 2),
                              std::pow(cfg_.move_heading_error * phi_err, 2)};
  const auto have = static_cast<double>(window_samples_);
  // Variance of the fused mean of axis k with `more` samples beyond those used.
  auto var_after = [&](int k, double more) {
    return 1.0 / (1.0 / prior_carried_[k].var + (have + more) / per_sample_var_[k]);
  };
  auto pos = [](const double* v) { return 0.5 * (v[0] + v[1]); };
  const double sample_var[3] = {per_sample_var_[0], per_sample_var_[1], per_sample_var_[2]};
  const double prior_var[3] = {prior_carried_[0].var, prior_carried_[1].var, prior_carried_[2].var};
  const double stay = std::max(samples_needed(pos_err, cfg_.position_z, cfg_.position_tolerance,
                                              pos(prior_var), pos(sample_var), have),
                               samples_needed(phi_err, cfg_.heading_z, cfg_.heading_tolerance,
                                              prior_var[2], sample_var[2], have));
  const double move_cost =
      (move_time(d, phi_err) + cfg_.command_delay + cfg_.settle_time) * sample_rate();
  auto move_after = [&](double more) {
    const double v[3] = {var_after(0, more), var_after(1, more), var_after(2, more)};
    const double carried[3] = {v[0] + move_var[0], v[1] + move_var[1], v[2] + move_var[2]};
    return more + move_cost +
           std::max({static_cast<double>(cfg_.min_samples),
                     samples_after_move(kMeanNorm2 * std::sqrt(pos(v)), cfg_.position_z,
                                        cfg_.position_tolerance, pos(carried), pos(sample_var)),
                     samples_after_move(kMeanNorm1 * std::sqrt(v[2]), cfg_.heading_z,
                                        cfg_.heading_tolerance, carried[2], sample_var[2])});
  };
  const double now = move_after(0.0);
  double best_later = HUGE_VAL;
  for (double more = 5.0; more <= 200.0; more += 5.0)
    best_later = std::min(best_later, move_after(more));
  const bool move = stay > now && now <= best_later;
  if (move || samples_.size() >= cfg_.max_samples) begin_move(t);
  return {};
}

}  // namespace mecanum
