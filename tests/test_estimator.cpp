#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "control/estimator.hpp"
#include "core/angle.hpp"
#include "core/frames.hpp"

using namespace mecanum;

namespace {

/// A vehicle driving a wavy path: body twist as a function of time.
Twist2 twist_at(double t) {
  return {150.0 + 50 * std::sin(0.5 * t), 80 * std::cos(0.3 * t), 0.4 * std::sin(0.2 * t)};
}

}  // namespace

TEST(Estimator, LatencyCompensatedNoisyTrackingWithOutliers) {
  Estimator est;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Pose2 truth{-1000, 200, 0.3};
  std::deque<std::pair<double, Pose2>>
      in_flight;  // (capture time, noisy pose) waiting out the latency
  const double dt = 0.01, latency = 0.02;
  double sum_sq = 0;
  int n = 0, outliers = 0;
  for (int k = 0; k < 2000; ++k) {
    const double t = k * dt;
    // The tracker captured the vehicle at t; the pose becomes available at t + latency.
    Pose2 seen{truth.x + noise(rng), truth.y + noise(rng), truth.phi + 0.005 * noise(rng)};
    if (u(rng) < 0.005) {
      seen.x += 150, ++outliers;  // a spurious reflection
    }
    if (u(rng) >= 0.01) in_flight.emplace_back(t, seen);  // 1 % dropouts
    while (!in_flight.empty() && in_flight.front().first + latency <= t + 1e-9) {
      est.measurement(in_flight.front().first, in_flight.front().second);
      in_flight.pop_front();
    }
    const Twist2 cmd = twist_at(t);
    est.command(t, cmd);
    if (t > 0.5) {
      const Pose2 e = est.pose_at(t);
      ASSERT_FALSE(est.lost(t)) << t;
      const double err = (e.position() - truth.position()).norm();
      ASSERT_LT(err, 10.0) << "t " << t;
      ASSERT_LT(std::abs(angle_diff(e.phi, truth.phi)), 0.02);
      sum_sq += err * err, ++n;
    }
    truth = integrate(truth, cmd, dt);
  }
  const double rms = std::sqrt(sum_sq / n);
  EXPECT_LT(rms,
            1.5);  // better than the raw tracker (1.4 mm per 2-D sample) and without its 20 ms lag
  EXPECT_EQ(static_cast<int>(est.rejected()), outliers);  // every spurious jump, and nothing else
}

TEST(Estimator, BridgesDropoutsThenDeclaresThePoseLost) {
  Estimator est;
  est.measurement(0.0, {0, 0, 0});
  est.command(0.0, {100, 0, 0});
  EXPECT_FALSE(est.lost(0.29));
  EXPECT_NEAR(est.pose_at(0.29).x, 29.0, 1e-9);  // predicted from the command
  EXPECT_TRUE(est.lost(0.31));
  est.measurement(0.30, {30, 0, 0});
  EXPECT_FALSE(est.lost(0.31));
}

TEST(Estimator, ALoneReflectionBeforeTheCameraGoesBlindIsALostPoseNotADisagreement) {
  // One spurious sample, then nothing: the tracker does not "keep reporting"
  // poses the wheels cannot explain, it reports nothing. Seen in the service's
  // fault sweep (tracker blind right after a reflection), named wrongly.
  EstimatorConfig cfg;
  Estimator est(cfg);
  for (int k = 0; k <= 10; ++k) est.measurement(k * 0.01, {0, 0, 0});
  EXPECT_EQ(est.measurement(0.11, {200, 0, 0}), Estimator::Update::kRejected);
  for (double t = 0.12; t < 1.0; t += 0.01) {
    const EstimatorStatus st = est.status(t);
    if (t <= 0.10 + cfg.bridge_time) {
      EXPECT_EQ(st, EstimatorStatus::kBridging) << t;
    } else {
      EXPECT_EQ(st, EstimatorStatus::kLost) << t;
    }
  }
}

TEST(Estimator, ResyncsWhenTheVehicleWasMovedByHandOnlyAfterResyncTime) {
  // Adapted: the estimator used to believe the 10th disagreeing sample alone,
  // which is how a 0.1 s reflection was followed. Now the samples must agree
  // with each other and with the wheels (at rest here) for resync_time.
  EstimatorConfig cfg;
  Estimator est(cfg);
  for (int k = 0; k <= 10; ++k) est.measurement(k * 0.01, {0, 0, 0});
  // The vehicle is carried 500 mm away: the poses disagree with the wheels ...
  int k = 11;
  Estimator::Update u{};
  for (; k < 1000 && (u = est.measurement(k * 0.01, {500, 0, 0.2})) == Estimator::Update::kRejected;
       ++k) {
    EXPECT_NEAR(est.pose_at(k * 0.01).x, 0.0, 1e-9);  // not followed
    ASSERT_TRUE(est.disagreement());                  // by how much, for the fault message
    EXPECT_NEAR(est.disagreement()->x, 500.0, 1e-9);
    const double since = k * 0.01 - 0.10;  // since the last accepted pose
    EXPECT_EQ(est.status(k * 0.01), since <= cfg.bridge_time ? EstimatorStatus::kBridging
                                                             : EstimatorStatus::kDisagreement)
        << k;
  }
  // ... until they have agreed for resync_time: then the tracker is believed.
  ASSERT_EQ(u, Estimator::Update::kResynced);
  EXPECT_FALSE(est.disagreement());  // resolved
  EXPECT_GE((k - 11) * 0.01, cfg.resync_time - 1e-9);
  EXPECT_LE((k - 11) * 0.01, cfg.resync_time + 0.011);
  EXPECT_NEAR(est.pose_at(k * 0.01).x, 500.0, 1e-9);
  EXPECT_NEAR(est.pose_at(k * 0.01).phi, 0.2, 1e-12);
  EXPECT_EQ(est.status(k * 0.01), EstimatorStatus::kTracking);
  EXPECT_EQ(est.resyncs(), 1u);
}

TEST(Estimator, StaleAndUninitialised) {
  Estimator est;
  EXPECT_TRUE(est.lost(0.0));
  EXPECT_FALSE(est.initialised());
  est.command(0.0, {100, 0, 0});  // no pose yet: nothing to predict from
  EXPECT_EQ(est.measurement(5.0, {1, 2, 3}), Estimator::Update::kInitialised);
  for (int k = 1; k < 200; ++k) est.command(5.0 + k * 0.01, {});
  EXPECT_EQ(est.measurement(1.0, {9, 9, 9}), Estimator::Update::kStale);  // older than the history
}
