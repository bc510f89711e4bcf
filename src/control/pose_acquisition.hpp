#pragma once
// The first pose: tracker samples are collected until several recent ones
// agree, so that a spurious reflection at start-up (a single sample 50-300 mm
// off) cannot become the start pose the path is planned from.
//
// Consensus is taken around the median (per axis, and of the headings
// relative to one of them), which a minority of wrong samples cannot move
// far; the samples within a tolerance of it agree, the others are dropped,
// not averaged in. The result is the mean of the agreeing samples, which
// must be enough (`required`) and a strict majority of those in the window.
// The vehicle is assumed to stand still meanwhile: samples of a moving one
// disagree and the acquisition waits.
//
// Pure and clock-free: the caller brings sample times and `now`. Memory and
// cost are bounded by `capacity` samples.

#include <cstddef>
#include <deque>
#include <string>

#include "core/pose2.hpp"

namespace mecanum {

struct PoseAcquisitionConfig {
  int required = 5;                  ///< agreeing samples needed
  double window = 0.3;               ///< s: samples older than the newest by more are dropped
  double position_tolerance = 10.0;  ///< mm from the consensus (tracker noise 1 mm + margin)
  double heading_tolerance = 0.03;   ///< rad from the consensus (noise 0.005 rad + margin)
  double max_age = 0.2;              ///< s: the newest sample must be at most this old at `now`
  std::size_t capacity = 32;         ///< samples kept at most (the newest)
};

enum class AcquisitionStatus {
  kReady,        ///< enough recent samples agree: pose is the start pose
  kTooFew,       ///< fewer samples in the window than required
  kDisagreeing,  ///< enough samples, but too few of them agree with each other
  kStale,        ///< the newest sample is older than max_age
};

const char* acquisition_status_name(AcquisitionStatus s);

struct Acquisition {
  AcquisitionStatus status = AcquisitionStatus::kTooFew;
  Pose2 pose;           ///< mean of the agreeing samples (kReady only)
  double t = 0;         ///< capture time of the newest agreeing sample (kReady only)
  int agreeing = 0;     ///< samples within the tolerances of the consensus
  int considered = 0;   ///< samples in the window
  double spread = 0;    ///< mm, largest distance of an agreeing sample from the result
  std::string message;  ///< why it is (not) ready, for people
  [[nodiscard]] bool ready() const { return status == AcquisitionStatus::kReady; }
};

class PoseAcquisition {
 public:
  explicit PoseAcquisition(const PoseAcquisitionConfig& cfg = {});
  /// A tracker sample of the vehicle pose (world frame) captured at t.
  /// Rejected (false) when not finite or older than the newest sample.
  bool add(double t, const Pose2& pose);
  /// The consensus as of `now` (>= the sample times).
  [[nodiscard]] Acquisition result(double now) const;
  void clear() { samples_.clear(); }
  [[nodiscard]] std::size_t size() const { return samples_.size(); }

 private:
  struct Sample {
    double t;
    Pose2 pose;
  };
  PoseAcquisitionConfig cfg_;
  std::deque<Sample> samples_;  ///< ordered by time, within the window of the newest
};

}  // namespace mecanum
