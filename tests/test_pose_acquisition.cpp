// Start pose acquisition: seeded synthetic tracker streams of a vehicle at
// rest (noise 1 mm / 0.005 rad, 100 Hz, 1 % dropouts) with reflections at
// chosen places among the samples.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "control/pose_acquisition.hpp"
#include "core/angle.hpp"

using namespace mecanum;

namespace {

struct Stream {
  std::mt19937_64 rng;
  std::normal_distribution<double> n{0.0, 1.0};
  std::uniform_real_distribution<double> u{0.0, 1.0};
  Pose2 truth;
  explicit Stream(std::uint64_t seed) : rng(seed) {
    truth = {-800 + 1600 * u(rng), -500 + 1000 * u(rng), wrap_angle(7 * u(rng))};
  }
  Pose2 seen() {
    return {truth.x + n(rng), truth.y + n(rng), wrap_angle(truth.phi + 0.005 * n(rng))};
  }
  /// A spurious reflection: the body 50..300 mm away in any direction.
  Pose2 reflection() {
    Pose2 p = seen();
    const double a = u(rng) * 2 * M_PI, d = 50 + 250 * u(rng);
    return {p.x + d * std::cos(a), p.y + d * std::sin(a), p.phi};
  }
};

void expect_near_truth(const Acquisition& a, const Pose2& truth, const std::string& what) {
  ASSERT_TRUE(a.ready()) << what << ": " << a.message;
  // The mean of >= 5 samples of sigma 1 mm: well within 2 mm; one reflection
  // averaged in would move it by >= 50 / 6 mm.
  EXPECT_LT((a.pose.position() - truth.position()).norm(), 2.0) << what;
  EXPECT_LT(std::abs(angle_diff(a.pose.phi, truth.phi)), 0.01) << what;
}

}  // namespace

TEST(PoseAcquisition, ASingleReflectionFirstMiddleOrLastIsNotTaken) {
  PoseAcquisitionConfig cfg;  // 5 agreeing samples
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    for (int at : {0, 2, 4, 5}) {  // first, middle, last of the first five, and the sixth
      Stream s(seed);
      PoseAcquisition acq(cfg);
      std::optional<Acquisition> first_ready;
      for (int k = 0; k < 12 && !first_ready; ++k) {
        const double t = 0.01 * k;
        acq.add(t, k == at ? s.reflection() : s.seen());
        const Acquisition a = acq.result(t + 0.02);
        if (a.ready()) first_ready = a;
        // While the reflection is among five samples, five cannot agree.
        if (k == 4 && at <= 4) {
          EXPECT_EQ(a.status, AcquisitionStatus::kDisagreeing) << "seed " << seed << " at " << at;
          EXPECT_EQ(a.agreeing, 4);
        }
      }
      const std::string what =
          "seed " + std::to_string(seed) + ", reflection " + std::to_string(at);
      ASSERT_TRUE(first_ready) << what;
      expect_near_truth(*first_ready, s.truth, what);
      // Ready on the 6th sample when the reflection came first, on the 5th when it comes last.
      EXPECT_EQ(first_ready->considered, at <= 4 ? 6 : 5) << what;
    }
  }
}

TEST(PoseAcquisition, NoisyStreamsWithDropoutsAndOccasionalReflections) {
  for (std::uint64_t seed = 100; seed < 200; ++seed) {
    Stream s(seed);
    PoseAcquisition acq;
    std::optional<Acquisition> ready;
    for (int k = 0; k < 100 && !ready; ++k) {
      const double t = 0.01 * k;
      if (s.u(s.rng) < 0.01) continue;                           // dropout
      acq.add(t, s.u(s.rng) < 0.1 ? s.reflection() : s.seen());  // 20x the real reflection rate
      if (const Acquisition a = acq.result(t); a.ready()) ready = a;
    }
    ASSERT_TRUE(ready) << seed;
    expect_near_truth(*ready, s.truth, "seed " + std::to_string(seed));
  }
}

TEST(PoseAcquisition, SaysWhyItIsNotReady) {
  Stream s(7);
  PoseAcquisition acq;
  EXPECT_EQ(acq.result(0).status, AcquisitionStatus::kTooFew);
  for (int k = 0; k < 4; ++k) acq.add(0.01 * k, s.seen());
  Acquisition a = acq.result(0.04);
  EXPECT_EQ(a.status, AcquisitionStatus::kTooFew);
  EXPECT_NE(a.message.find("need 5"), std::string::npos) << a.message;
  acq.add(0.04, s.seen());
  EXPECT_TRUE(acq.result(0.05).ready());
  // Half the samples elsewhere (a ghost that agrees with itself): no majority.
  for (int k = 5; k < 10; ++k) {
    Pose2 ghost = s.seen();
    ghost.x += 120;
    acq.add(0.01 * k, ghost);
  }
  a = acq.result(0.10);
  EXPECT_EQ(a.status, AcquisitionStatus::kDisagreeing) << a.message;
  EXPECT_NE(a.message.find("agree"), std::string::npos);
  // The tracker stopped delivering: what was seen is too old to start from.
  a = acq.result(0.10 + 0.25);
  EXPECT_EQ(a.status, AcquisitionStatus::kStale);
  EXPECT_NE(a.message.find("ms old"), std::string::npos) << a.message;
  // Old samples leave the window: five fresh ones are enough again.
  for (int k = 0; k < 5; ++k) acq.add(1.0 + 0.01 * k, s.seen());
  expect_near_truth(acq.result(1.05), s.truth, "after the window moved on");
  EXPECT_EQ(acq.result(1.05).considered, 5);
}

TEST(PoseAcquisition, HeadingsAcrossPiAndInvalidInput) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 0.005);
  PoseAcquisition acq;
  EXPECT_FALSE(acq.add(0.0, {NAN, 0, 0}));
  EXPECT_FALSE(acq.add(0.0, {0, 0, INFINITY}));
  for (int k = 0; k < 6; ++k) ASSERT_TRUE(acq.add(0.01 * k, {10, 20, wrap_angle(M_PI + n(rng))}));
  EXPECT_FALSE(acq.add(0.0, {10, 20, 0}));  // older than the newest
  const Acquisition a = acq.result(0.06);
  ASSERT_TRUE(a.ready()) << a.message;
  EXPECT_LT(std::abs(angle_diff(a.pose.phi, M_PI)), 0.01);  // not the mean of +-pi, i.e. 0
}

TEST(PoseAcquisition, BoundedMemory) {
  Stream s(9);
  PoseAcquisitionConfig cfg;
  cfg.window = 1e9;  // only the capacity limits
  PoseAcquisition acq(cfg);
  for (int k = 0; k < 10000; ++k) acq.add(0.001 * k, s.seen());
  EXPECT_EQ(acq.size(), cfg.capacity);
  expect_near_truth(acq.result(10.0), s.truth, "capacity");
}
