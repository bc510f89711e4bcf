#pragma once
// Simulated overhead tracker: samples the marker pair on the vehicle at a
// fixed rate, delivers each sample after a latency, with Gaussian noise,
// dropouts (body not found) and outliers like the spurious reflections the
// thesis saw. Seeded; TrackerNoise::ideal() turns every effect off.

#include <cstdint>
#include <deque>
#include <optional>
#include <random>

#include "control/marker_mount.hpp"
#include "core/pose2.hpp"

namespace mecanum::sim {

struct TrackerNoise {
  double rate_hz = 100.0;
  double latency_s = 0.020;
  double sigma_position = 1.0;                     ///< mm, per axis
  double sigma_heading = 0.005;                    ///< rad
  double dropout = 0.01;                           ///< probability that a sample finds no body
  double outlier = 0.005;                          ///< probability of a spurious jump
  double outlier_min = 50.0, outlier_max = 300.0;  ///< mm, jump size
  static TrackerNoise ideal() { return {100.0, 0.0, 0.0, 0.0, 0.0, 0.0, 50.0, 300.0}; }
};

struct TrackerSample {
  double t_capture = 0;    ///< s, when the camera saw it
  double t_available = 0;  ///< s, when the server can hand it out
  bool found = false;      ///< false: body not found (dropout)
  bool outlier = false;    ///< ground truth for tests: this sample is a spurious jump
  Pose2 body;              ///< marker-pair frame (origin at the large marker), world frame
};

class TrackerModel {
 public:
  TrackerModel(const TrackerNoise& noise, const MarkerMount& mount, std::uint64_t seed);
  /// Called as simulated time advances with the true vehicle pose; captures when due.
  void observe(double t, const Pose2& vehicle);
  /// Newest sample available at time t (none before the first one is ready).
  [[nodiscard]] std::optional<TrackerSample> latest(double t) const;
  [[nodiscard]] const TrackerNoise& noise() const { return noise_; }
  void set_dropout(double p) { noise_.dropout = p; }
  void set_outlier(double p) { noise_.outlier = p; }
  /// A slower tracker from now on: `rate_hz` frames per second, each `latency_s` late.
  void set_timing(double rate_hz, double latency_s) {
    noise_.rate_hz = rate_hz;
    noise_.latency_s = latency_s;
  }
  /// Fault injection: samples captured in [t_from, t_to) are shifted by
  /// `offset` (world frame, mm), a reflection that agrees with itself and
  /// moves with the vehicle; they are marked `outlier`. Draws no random
  /// numbers, so a seed gives the same run apart from the shift.
  void set_offset(double t_from, double t_to, const Vec2& offset) {
    offset_from_ = t_from, offset_to_ = t_to, offset_ = offset;
  }

 private:
  TrackerNoise noise_;
  MarkerMount mount_;
  std::mt19937_64 rng_;
  double next_capture_ = 0;
  std::deque<TrackerSample> pending_;  ///< captured, ordered by availability
  std::optional<TrackerSample> delivered_;
  double offset_from_ = 0, offset_to_ = 0;
  Vec2 offset_{};
};

}  // namespace mecanum::sim
