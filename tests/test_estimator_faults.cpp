// The estimator against seeded synthetic tracker streams with faults:
// reflections (a consistent offset for 0.1..1 s), a vehicle really displaced,
// wheels spinning on the spot, dropouts. The synthetic world knows the truth;
// every assertion compares the estimate with it.
//
// World: the vehicle drives at 200 mm/s along a line or a curve; its true
// motion differs from the command (3 % forward loss, 8 % sideways loss, a
// 4 mm/s sideways creep, 2 % less rotation), as Mecanum wheels do; the wheel
// odometry sees the true motion with a 0.5 % scale error, every 10 ms, 20 ms
// late; the tracker sees the true pose with sigma 1 mm / 0.005 rad at 100 Hz,
// 20 ms late, 1 % dropouts.
#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <functional>
#include <optional>
#include <random>
#include <string>

#include "control/estimator.hpp"
#include "core/angle.hpp"
#include "core/frames.hpp"

using namespace mecanum;

namespace {

constexpr double kDt = 0.01, kLatency = 0.02;

enum class Path { kLine, kCurve };

Twist2 command_for(Path p) {
  // 200 mm/s; the curve has a radius of 400 mm and drives partly sideways.
  return p == Path::kLine ? Twist2{200, 0, 0} : Twist2{160, 120, 0.5};
}

Twist2 true_motion(const Twist2& cmd) {
  return {0.97 * cmd.vx, 0.92 * cmd.vy + 4.0, 0.98 * cmd.omega};
}

struct Scenario {
  Path path = Path::kLine;
  std::uint64_t seed = 1;
  double duration = 4.0;
  bool odometry = true;
  double dropout = 0.01;
  /// Added to the tracker's sample captured at t (a reflection): offset or none.
  std::function<std::optional<Vec2>(double t)> reflection;
  /// Unexplained true motion (world frame, mm) added to the truth during [t, t + dt).
  std::function<Vec2(double t)> push;
  /// The tracker sees nothing during these captures (longer dropouts).
  std::function<bool(double t)> blind;
  /// The wheels turn as commanded but the vehicle does not move (spinning on the spot) from then.
  double stuck_from = 1e9;
};

struct Tick {
  double t;
  Pose2 truth, estimate;
  EstimatorStatus status;
};

struct Outcome {
  std::vector<Tick> ticks;
  int reflections_accepted = 0;  ///< reflected samples the estimator accepted
  int reflections_seen = 0;
  int resyncs = 0;
};

Outcome simulate(const Scenario& s, EstimatorConfig cfg = {}) {
  std::mt19937_64 rng(s.seed);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Estimator est(cfg);
  Pose2 truth{-600 + 50 * u(rng), 300 * u(rng) - 150, u(rng) * 6.0};
  Pose2 odom{};  // the firmware's own frame: starts anywhere, here at 0
  struct Pending {
    double t_capture;
    Pose2 pose;
    bool reflected;
  };
  std::deque<Pending> tracker;
  std::deque<std::pair<double, Pose2>> wheels;
  Outcome run;
  const Twist2 cmd = command_for(s.path);
  est.initialise(0.0, truth);  // a start pose as PoseAcquisition yields it
  for (int k = 0; k * kDt <= s.duration + 1e-9; ++k) {
    const double t = k * kDt;
    // The tracker captures the true pose now and delivers it 20 ms later.
    Pose2 seen{truth.x + n(rng), truth.y + n(rng), truth.phi + 0.005 * n(rng)};
    const bool dropped = u(rng) < s.dropout || (s.blind && s.blind(t));
    bool reflected = false;
    if (s.reflection)
      if (const auto off = s.reflection(t)) {
        seen.x += off->x, seen.y += off->y;
        reflected = true;
      }
    if (!dropped) tracker.push_back({t, seen, reflected});
    wheels.emplace_back(t, odom);
    while (!tracker.empty() && tracker.front().t_capture + kLatency <= t + 1e-9) {
      const auto r = est.measurement(tracker.front().t_capture, tracker.front().pose);
      if (tracker.front().reflected) {
        ++run.reflections_seen;
        run.reflections_accepted +=
            r == Estimator::Update::kAccepted || r == Estimator::Update::kResynced;
      }
      run.resyncs += r == Estimator::Update::kResynced;
      tracker.pop_front();
    }
    while (s.odometry && !wheels.empty() && wheels.front().first + kLatency <= t + 1e-9) {
      est.odometry(wheels.front().first, wheels.front().second);
      wheels.pop_front();
    }
    est.command(t, cmd);
    run.ticks.push_back({t, truth, est.pose_at(t), est.status(t)});
    // The world moves on: the wheels as commanded (less their losses), the
    // odometry as the wheels turned, the vehicle as the wheels and pushes make it.
    const Twist2 wheel_motion = true_motion(cmd);
    Pose2 step = integrate({}, wheel_motion, kDt);
    odom = compose(odom, {step.x * 1.005, step.y * 1.005, step.phi});
    if (t >= s.stuck_from) step = {};
    truth = compose(truth, step);
    if (s.push) {
      const Vec2 p = s.push(t);
      truth.x += p.x, truth.y += p.y;
    }
  }
  return run;
}

double error_at(const Tick& k) {
  return (k.estimate.position() - k.truth.position()).norm();
}

std::string name(const Scenario& s, double size, double onset, double length) {
  return (s.path == Path::kLine ? std::string("line") : std::string("curve")) + " seed " +
         std::to_string(s.seed) + " +" + std::to_string(static_cast<int>(size)) + " mm at " +
         std::to_string(onset) + " s for " + std::to_string(length) + " s" +
         (s.odometry ? "" : " (commands only)");
}

}  // namespace

TEST(EstimatorFaults, ReflectionsOf80And150MmForUpToOneSecondAreNeverFollowed) {
  const EstimatorConfig cfg;
  int runs = 0, disagreements = 0;
  double worst = 0;
  for (Path path : {Path::kLine, Path::kCurve})
    for (std::uint64_t seed = 1; seed <= 4; ++seed)
      for (double size : {80.0, 150.0})
        for (double onset : {1.0, 1.375, 2.004})
          for (double length : {0.1, 0.29, 0.3, 0.31, 1.0}) {
            Scenario s;
            s.path = path;
            s.seed = seed;
            // Each seed its own direction: a consistent offset in the world frame.
            const double dir = 0.9 * static_cast<double>(seed);
            const Vec2 offset{size * std::cos(dir), size * std::sin(dir)};
            s.reflection = [=](double t) -> std::optional<Vec2> {
              if (t >= onset - 1e-9 && t < onset + length - 1e-9) return offset;
              return std::nullopt;
            };
            const Outcome r = simulate(s, cfg);
            const std::string what = name(s, size, onset, length);
            ++runs;
            EXPECT_GT(r.reflections_seen, 0) << what;
            EXPECT_EQ(r.reflections_accepted, 0) << what;
            EXPECT_EQ(r.resyncs, 0) << what;
            bool disagreed = false;
            for (const Tick& k : r.ticks) {
              if (k.t < 0.3) continue;  // the gain has settled the start
              worst = std::max(worst, error_at(k));
              ASSERT_LT(error_at(k), 5.0) << what << " at t " << k.t;
              ASSERT_LT(std::abs(angle_diff(k.estimate.phi, k.truth.phi)), 0.02) << what;
              disagreed = disagreed || k.status == EstimatorStatus::kDisagreement;
              ASSERT_NE(k.status, EstimatorStatus::kLost) << what << " at t " << k.t;
              // Longer than the bridge: the status says so, until the tracker agrees again.
              if (k.t > onset + cfg.bridge_time + kLatency + 0.015 && k.t < onset + length) {
                ASSERT_EQ(k.status, EstimatorStatus::kDisagreement) << what << " at t " << k.t;
              }
              if (k.t > onset + length + kLatency + 0.05) {
                ASSERT_EQ(k.status, EstimatorStatus::kTracking) << what << " at t " << k.t;
              }
            }
            // Shorter than the bridge minus the latency: no fault at all.
            if (length + kLatency < cfg.bridge_time - 0.02) {
              EXPECT_FALSE(disagreed) << what;
            }
            disagreements += disagreed;
          }
  EXPECT_EQ(runs, 240);
  EXPECT_GT(disagreements, 0);
  RecordProperty("worst_error_mm", std::to_string(worst));
}

TEST(EstimatorFaults, WithoutOdometryTheCommandsBridgeAShortReflection) {
  // Only the commands stand in for the wheels: their error (3 % forward,
  // 8 % sideways) accumulates while the reflection is bridged, yet a 0.3 s
  // reflection is still not followed.
  for (Path path : {Path::kLine, Path::kCurve})
    for (std::uint64_t seed = 1; seed <= 4; ++seed)
      for (double length : {0.1, 0.3}) {
        Scenario s;
        s.path = path;
        s.seed = seed;
        s.odometry = false;
        s.reflection = [=](double t) -> std::optional<Vec2> {
          if (t >= 1.5 && t < 1.5 + length) return Vec2{150, 0};
          return std::nullopt;
        };
        const Outcome r = simulate(s);
        const std::string what = name(s, 150, 1.5, length);
        EXPECT_EQ(r.reflections_accepted, 0) << what;
        for (const Tick& k : r.ticks) {
          if (k.t > 0.3) {
            ASSERT_LT(error_at(k), 5.0) << what << " at t " << k.t;
          }
        }
      }
}

TEST(EstimatorFaults, ADisplacedVehicleIsReportedNotFollowed) {
  // Pushed 100 mm within 50 ms (2 m/s, far beyond what the wheels did): the
  // tracker is right, but a jump like that looks like a reflection. The
  // estimator must not drive on silently: within bridge time + latency it
  // reports the disagreement (the service stops), and it re-synchronises
  // only after resync_time of samples that agree with each other and the wheels.
  const EstimatorConfig cfg;
  for (Path path : {Path::kLine, Path::kCurve})
    for (std::uint64_t seed = 1; seed <= 4; ++seed)
      for (double onset : {1.0, 1.333}) {
        Scenario s;
        s.path = path;
        s.seed = seed;
        s.duration = onset + 3.0;
        s.push = [=](double t) {
          return t >= onset - 1e-9 && t < onset + 0.05 - 1e-9 ? Vec2{0, 100.0 * kDt / 0.05}
                                                              : Vec2{};
        };
        const Outcome r = simulate(s, cfg);
        const std::string what = name(s, 100, onset, 0.05) + " push";
        std::optional<double> reported, resynced;
        for (const Tick& k : r.ticks) {
          if (!reported && k.status == EstimatorStatus::kDisagreement) reported = k.t;
          if (reported && !resynced && k.status == EstimatorStatus::kTracking) resynced = k.t;
        }
        ASSERT_TRUE(reported) << what;
        EXPECT_LE(*reported, onset + 0.05 + cfg.bridge_time + kLatency + 0.02) << what;
        EXPECT_GE(*reported, onset + cfg.bridge_time) << what;
        ASSERT_TRUE(resynced) << what;
        EXPECT_GE(*resynced, onset + cfg.resync_time) << what;
        EXPECT_EQ(r.resyncs, 1) << what;
        // Then the estimate is where the vehicle really is.
        for (const Tick& k : r.ticks) {
          if (k.t > *resynced + 0.1) {
            ASSERT_LT(error_at(k), 5.0) << what << " at t " << k.t;
          }
        }
      }
}

TEST(EstimatorFaults, AGhostStandingStillWhileTheVehicleDrivesIsNeverTaken) {
  // A stray marker pair on the floor: the tracker reports one fixed pose for
  // 3 s while the wheels say the vehicle drives on. The samples agree with
  // each other but not with the wheels: no re-synchronisation, ever.
  for (Path path : {Path::kLine, Path::kCurve})
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      Scenario s;
      s.path = path;
      s.seed = seed;
      s.duration = 5.0;
      std::optional<Vec2> ghost_at;
      Pose2 at_onset{};
      // The ghost sits 120 mm beside where the vehicle was at t = 1 s.
      const auto base = simulate(s).ticks;
      for (const Tick& k : base)
        if (std::abs(k.t - 1.0) < 1e-9) at_onset = k.truth;
      s.reflection = [&](double t) -> std::optional<Vec2> {
        if (t < 1.0 || t >= 4.0) return std::nullopt;
        for (const Tick& k : base)
          if (std::abs(k.t - t) < 1e-9)
            return Vec2{at_onset.x + 120 - k.truth.x, at_onset.y - k.truth.y};
        return std::nullopt;
      };
      const Outcome r = simulate(s);
      EXPECT_EQ(r.resyncs, 0) << seed;
      EXPECT_EQ(r.reflections_accepted, 0) << seed;
      for (const Tick& k : r.ticks) {
        if (k.t > 0.3) {
          ASSERT_LT(error_at(k), 5.0) << seed << " at t " << k.t;
        }
      }
    }
}

TEST(EstimatorFaults, WheelsSpinningOnTheSpotAreFollowedThroughTheTracker) {
  // The wheels (and the odometry) turn, the vehicle stands: a gradual
  // disagreement of 194 mm/s, which the tracker shows sample by sample. The
  // estimate follows the tracker, not the wheels (which claim 480 mm more by
  // the end), so the drive loop sees the deviation. Its lag is what a 0.4
  // gain and 20 ms latency leave against a motion model 194 mm/s wrong:
  // about (1 / 0.4 + 2) samples of 1.94 mm.
  for (Path path : {Path::kLine, Path::kCurve})
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      Scenario s;
      s.path = path;
      s.seed = seed;
      s.stuck_from = 1.5;
      const Outcome r = simulate(s);
      for (const Tick& k : r.ticks) {
        if (k.t < 0.3) continue;
        ASSERT_LT(error_at(k), 15.0) << seed << " at t " << k.t;
        ASSERT_NE(k.status, EstimatorStatus::kDisagreement) << seed << " at t " << k.t;
        ASSERT_NE(k.status, EstimatorStatus::kLost) << seed << " at t " << k.t;
      }
      EXPECT_LT(error_at(r.ticks.back()), 15.0);
    }
}

TEST(EstimatorFaults, NormalStreamsWithDropoutsAreUnaffected) {
  for (Path path : {Path::kLine, Path::kCurve})
    for (std::uint64_t seed = 1; seed <= 6; ++seed)
      for (double gap : {0.0, 0.1, 0.25}) {
        Scenario s;
        s.path = path;
        s.seed = seed;
        s.blind = [=](double t) { return t >= 2.0 && t < 2.0 + gap - 1e-9; };
        const Outcome r = simulate(s);
        double sum_sq = 0;
        int n = 0;
        for (const Tick& k : r.ticks) {
          if (k.t < 0.3) continue;
          ASSERT_LT(error_at(k), 5.0) << seed << " gap " << gap << " at t " << k.t;
          ASSERT_NE(k.status, EstimatorStatus::kLost) << seed << " gap " << gap << " at " << k.t;
          ASSERT_NE(k.status, EstimatorStatus::kDisagreement) << seed;
          sum_sq += error_at(k) * error_at(k), ++n;
        }
        EXPECT_LT(std::sqrt(sum_sq / n), 1.5) << seed;  // better than a raw 2-D sample (1.4 mm)
      }
}

TEST(EstimatorFaults, ALongDropoutIsLostNotDisagreementAndRecovers) {
  const EstimatorConfig cfg;
  Scenario s;
  s.dropout = 0;
  s.blind = [](double t) { return t >= 2.0 && t < 2.5; };
  const Outcome r = simulate(s, cfg);
  for (const Tick& k : r.ticks) {
    if (k.t > 2.0 + cfg.bridge_time - kDt + 0.01 && k.t < 2.5) {
      EXPECT_EQ(k.status, EstimatorStatus::kLost) << k.t;
    }
    if (k.t > 2.5 + kLatency + 0.005) {
      EXPECT_EQ(k.status, EstimatorStatus::kTracking) << k.t;
    }
    if (k.t > 0.3) {
      EXPECT_LT(error_at(k), 5.0) << k.t;  // the wheels bridged 0.5 s
    }
  }
}

TEST(EstimatorFaults, OdometryReplacesTheCommandedMotion) {
  // Blind for 1 s: with odometry the estimate stays within millimetres,
  // on the commands alone it drifts by their error (several mm per second).
  for (bool with : {true, false}) {
    Scenario s;
    s.path = Path::kCurve;
    s.odometry = with;
    s.dropout = 0;
    s.blind = [](double t) { return t >= 2.0 && t < 3.0; };
    const Outcome r = simulate(s);
    double worst = 0;
    for (const Tick& k : r.ticks)
      if (k.t > 2.0 && k.t < 3.0) worst = std::max(worst, error_at(k));
    if (with) {
      EXPECT_LT(worst, 3.0);
    } else {
      EXPECT_GT(worst, 8.0);  // the commands' error: why odometry is the better bridge
    }
  }
}

TEST(EstimatorFaults, AnOdometryRestartIsNotAMotion) {
  // The firmware restarts and its odometry begins again at 0 (or jumps):
  // the reading only re-anchors, the estimate does not jump with it.
  Estimator est;
  est.initialise(0.0, {100, 200, 0.5});
  est.command(0.0, {100, 0, 0});
  est.odometry(0.00, {5000, -3000, 0.0});
  est.odometry(0.01, {5001, -3000, 0.0});  // 1 mm ahead in 10 ms: a motion
  est.odometry(0.02, {0, 0, 0});           // restart: 5.8 m in 10 ms
  est.odometry(0.03, {1, 0, 0});           // 1 mm again, from the new origin
  const Pose2 p = est.pose_at(0.03);
  // 3 mm along the heading: 1 (wheels) + 1 (the command across the restart) + 1 (wheels).
  EXPECT_NEAR(p.x, 100 + 3 * std::cos(0.5), 1e-9);
  EXPECT_NEAR(p.y, 200 + 3 * std::sin(0.5), 1e-9);
}

TEST(EstimatorFaults, InvalidInputIsIgnored) {
  Estimator est;
  EXPECT_EQ(est.measurement(NAN, {0, 0, 0}), Estimator::Update::kInvalid);
  EXPECT_EQ(est.measurement(0.0, {0, INFINITY, 0}), Estimator::Update::kInvalid);
  EXPECT_FALSE(est.initialised());
  EXPECT_EQ(est.status(0.0), EstimatorStatus::kUninitialised);
  est.initialise(0.0, {10, 20, 0});
  est.command(0.0, {NAN, 0, 0});
  est.odometry(0.0, {0, 0, 0});
  est.odometry(0.01, {NAN, 0, 0});
  est.odometry(0.02, {0, 0, 0});
  est.odometry(0.01, {5, 0, 0});  // out of order
  EXPECT_EQ(est.pose_at(0.1), (Pose2{10, 20, 0}));
  EXPECT_EQ(est.status(0.1), EstimatorStatus::kTracking);
  EXPECT_STREQ(estimator_status_name(EstimatorStatus::kDisagreement),
               "tracker and wheels disagree");
}
