#include <gtest/gtest.h>

#include <cmath>

#include "core/angle.hpp"
#include "sim/lockstep_world.hpp"
#include "world_fixtures.hpp"

using namespace mecanum;
using namespace mecanum::sim;
using mecanum::testing::drive;
using mecanum::testing::open_hall;

namespace {}  // namespace

TEST(SimVehicle, ExtendedCommandMovesAsTheKinematicsPredict) {
  LockstepWorld w(open_hall(), WorldConfig::ideal_world());
  drive(w, "V 100 0 0\n", 3.0);
  // 3 s at 100 mm/s, minus what the ramp (v^2 / 2a = 6.25 mm at 800 mm/s^2), the wheel lag
  // (v * tau = 5 mm) and the late start cost: the line's 10 bytes on the wire (1.74 ms at 57600
  // baud) and the firmware's 2 ms quiet gap, 0.37 mm. What is left for the wheel PI loop and the
  // encoder quantisation: 1 mm (it measures 0.05 mm).
  EXPECT_NEAR(w.vehicle().pose().x, 300.0 - 6.25 - 5.0 - 100 * 0.00374, 1.0);
  EXPECT_NEAR(w.vehicle().pose().y, 0.0, 0.5);
  EXPECT_NEAR(w.vehicle().pose().phi, 0.0, 0.002);
  EXPECT_NE(w.host_read().find("ok"), std::string::npos);
}

TEST(SimVehicle, LegacyLineAndRotation) {
  LockstepWorld w(open_hall(), WorldConfig::ideal_world());
  drive(w, "150:3.1416:0.0000\n", 2.0);  // rad pi = to the vehicle's left
  // As above at 150 mm/s: ramp 14.06 mm, lag 7.5 mm, 18 bytes + quiet gap 5.1 ms = 0.77 mm.
  EXPECT_NEAR(w.vehicle().pose().x, 0.0, 0.5);
  EXPECT_NEAR(w.vehicle().pose().y, 300.0 - 14.06 - 7.5 - 150 * 0.0051, 1.0);
  drive(w, "V 0 0 0.5\n", 2.0);
  // 2 s at 0.5 rad/s: ramp w^2 / 2 alpha = 0.0156 rad at 8 rad/s^2, lag w * tau = 0.025 rad,
  // late start 3.74 ms = 0.0019 rad.
  EXPECT_NEAR(w.vehicle().pose().phi, 1.0 - 0.0156 - 0.025 - 0.0019, 0.005);
}

TEST(SimVehicle, WatchdogStopsTheVehicleWhenTheLinkGoesSilent) {
  WorldConfig cfg;  // default noise and link latency
  cfg.seed = 3;
  LockstepWorld w(open_hall(), cfg);
  w.host_write("V 300 0 0\n");
  w.advance(0.5);
  const double x_half = w.vehicle().pose().x;
  EXPECT_GT(x_half, 50.0);
  w.advance(0.5);  // command + 30 ms latency + 500 ms timeout + 300 ms stop < 1 s
  const double x_stop = w.vehicle().pose().x;
  w.advance(1.0);
  EXPECT_NEAR(w.vehicle().pose().x, x_stop, 1.0);  // no creeping
  EXPECT_EQ(w.vehicle().firmware().state(), mecanum_fw::State::kTimeout);
  EXPECT_NE(w.host_read().find("[MSG:link timeout, stopping]"), std::string::npos);
}

TEST(SimVehicle, CollisionStopsAndNamesTheObstacle) {
  Scene s = open_hall();
  s.obstacles = {CircleObstacle{{800, 0}, 100}};
  LockstepWorld w(s, WorldConfig::ideal_world());
  drive(w, "V 200 0 0\n", 6.0);
  ASSERT_TRUE(w.vehicle().collided());
  EXPECT_NE(w.vehicle().collision().find("obstacle 0"), std::string::npos)
      << w.vehicle().collision();
  EXPECT_LE(w.vehicle().pose().x, 800 - 100 - 275 + 1e-6);
  EXPECT_GT(w.vehicle().pose().x, 800 - 100 - 275 - 5);
}

TEST(SimVehicle, SameSeedSameRunBitForBit) {
  auto run = [](std::uint64_t seed) {
    WorldConfig cfg;
    cfg.seed = seed;
    LockstepWorld w(open_hall(), cfg);
    drive(w, "V 150 50 0.3\n", 2.0);
    const auto t = w.tracker();
    return std::make_tuple(w.vehicle().pose(), w.host_read(), t ? t->body : Pose2{});
  };
  const auto a = run(7), b = run(7), c = run(8);
  EXPECT_EQ(std::get<0>(a), std::get<0>(b));
  EXPECT_EQ(std::get<1>(a), std::get<1>(b));
  EXPECT_EQ(std::get<2>(a), std::get<2>(b));
  EXPECT_NE(std::get<0>(a), std::get<0>(c));  // slip is seeded
}

TEST(SimTracker, NoiseStatisticsMatchTheirSettings) {
  TrackerNoise n;  // defaults: 1 mm, 0.005 rad, 1 % dropouts, 0.5 % outliers, 20 ms
  TrackerModel tracker(n, MarkerMount{}, 42);
  const Pose2 truth{500, -200, 0.3};
  const int samples = 100000;
  double sx = 0, sxx = 0, sphi = 0, sphiphi = 0;
  int found = 0, dropped = 0, outliers = 0, clean = 0;
  double last_capture = -1;
  for (int k = 1; k <= samples; ++k) {
    const double t = k / n.rate_hz;
    tracker.observe(t, truth);
    const auto s = tracker.latest(t);
    if (!s.has_value()) {
      ASSERT_LT(t, n.latency_s + 1e-9);  // only before the first sample is ready
      continue;
    }
    if (s->t_capture == last_capture) continue;
    last_capture = s->t_capture;
    ASSERT_NEAR(s->t_available - s->t_capture, 0.020, 1e-9);
    if (!s->found) {
      ++dropped;
      continue;
    }
    ++found;
    if (s->outlier) {
      ++outliers;
      const double jump = (s->body.position() - truth.position()).norm();
      EXPECT_GT(jump, 50 - 6);  // 50..300 mm plus noise
      EXPECT_LT(jump, 300 + 6);
      continue;
    }
    ++clean;
    const double ex = s->body.x - truth.x, ephi = angle_diff(s->body.phi, truth.phi);
    sx += ex, sxx += ex * ex, sphi += ephi, sphiphi += ephi * ephi;
  }
  const int total = found + dropped;
  ASSERT_GT(total, samples * 0.99);
  const double mean = sx / clean, sigma = std::sqrt(sxx / clean - mean * mean);
  const double mean_phi = sphi / clean,
               sigma_phi = std::sqrt(sphiphi / clean - mean_phi * mean_phi);
  EXPECT_NEAR(mean, 0.0, 0.02);
  EXPECT_NEAR(sigma, 1.0, 0.02);
  EXPECT_NEAR(mean_phi, 0.0, 1e-4);
  EXPECT_NEAR(sigma_phi, 0.005, 1e-4);
  EXPECT_NEAR(static_cast<double>(dropped) / total, 0.01, 0.0015);
  EXPECT_NEAR(static_cast<double>(outliers) / found, 0.005, 0.001);
}

TEST(SimTracker, IdealIsExactAndImmediate) {
  TrackerModel tracker(TrackerNoise::ideal(), MarkerMount{0.0, {-40, 0}}, 1);
  const Pose2 truth{100, 200, 1.0};
  tracker.observe(0.0, truth);
  const auto s = tracker.latest(0.0);
  ASSERT_TRUE(s && s->found);
  const Pose2 back = vehicle_pose_from_body(MarkerMount{0.0, {-40, 0}}, s->body);
  EXPECT_NEAR(back.x, truth.x, 1e-9);
  EXPECT_NEAR(back.y, truth.y, 1e-9);
  EXPECT_NEAR(back.phi, truth.phi, 1e-12);
}

TEST(SimLink, BaudRateLatencyOrderAndLoss) {
  LinkModel link({57600, 0.010, 0.030, 0.0, 0.0}, 5);
  for (int i = 0; i < 100; ++i) link.send(0.0, static_cast<uint8_t>(i));
  uint8_t b = 0;
  EXPECT_FALSE(link.receive(0.0105, b));  // the first byte needs 10 bits on the wire + >= 10 ms
  int got = 0;
  double t = 0;
  for (; t < 0.2 && got < 100; t += 1e-5) {
    while (link.receive(t, b)) {
      ASSERT_EQ(b, got);  // in order
      ++got;
    }
  }
  EXPECT_EQ(got, 100);
  EXPECT_GE(t, 100 * 10 / 57600.0 + 0.010);  // 17.4 ms of wire time at least
  EXPECT_LE(t, 100 * 10 / 57600.0 + 0.030 + 1e-4);

  LinkModel lossy({57600, 0, 0, 0.2, 0.1}, 9);
  int sent = 20000, received = 0, changed = 0;
  for (int i = 0; i < sent; ++i) lossy.send(i * 1e-3, 0x55);
  while (lossy.receive(1e9, b)) ++received, changed += b != 0x55;
  EXPECT_NEAR(static_cast<double>(received) / sent, 0.8, 0.015);
  EXPECT_NEAR(static_cast<double>(changed) / received, 0.1, 0.015);
}
