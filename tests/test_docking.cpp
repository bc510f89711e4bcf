// Docking at the goal: judged on the TRUE pose of the simulated vehicle (the
// service never sees it) over scenes x seeds at the default noise (tracker
// sigma 1 mm / 0.005 rad, 1 % dropouts, 0.5 % reflections, radio 10-30 ms,
// motor lag, slip), and the docking state machine alone on synthetic samples.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include <fmt/format.h>

#include "control/docking.hpp"
#include "core/angle.hpp"
#include "service_rig.hpp"
#include "sweep.hpp"

using namespace mecanum;
using namespace mecanum::testing;
using service::MissionStatus;

namespace {

struct Outcome {
  service::MissionInfo mission;
  double planned_end = 0;  ///< service time at which the mission's reference ends
  double position_error = 0, heading_error = 0;  ///< true, once the mission ended
  double min_clearance = 1e300;
};

Outcome dock(const Scene& scene, std::uint64_t seed, service::MissionRequest req) {
  ServiceRig rig(scene, seed);
  rig.start();
  const auto r = rig.svc().submit(req);
  EXPECT_TRUE(r.ok()) << r.message;
  Outcome o;
  // The planned end: when the first trajectory starts, plus its duration.
  rig.wait_for(
      [&](const service::ServiceState& s) {
        if (s.mission && s.mission->id == r.mission_id &&
            s.mission->status == MissionStatus::kActive && s.mission->eta_s > 0) {
          o.planned_end = s.t + s.mission->eta_s;
          return true;
        }
        return s.mission && s.mission->ended();
      },
      30);
  o.mission = rig.wait_mission(r.mission_id);
  const auto outline = ConfigurationSpace::vehicle_outline(scene);
  for (const TruthSample& t : rig.truth()) {
    o.min_clearance = std::min(o.min_clearance, outline.clearance(t.pose.position()));
    if (t.t <= o.mission.ended_t) {
      o.position_error = (t.pose.position() - req.goal.position()).norm();
      o.heading_error = std::abs(angle_diff(t.pose.phi, req.goal.phi));
    }
  }
  return o;
}

}  // namespace

TEST(DockingService, TrueFinalErrorBelowTheTrackerNoiseOnScenesAndSeeds) {
  int runs = 0, in_time = 0, heading_in = 0;
  for (const char* name : {"corridor", "thesis-lab", "untuned-gap", "untuned-pillars"}) {
    const Scene scene = load_test_scene(name);
    for (std::uint64_t seed = 1; seed <= static_cast<std::uint64_t>(sweep(5)); ++seed) {
      const Outcome o = dock(scene, seed, {scene.goal, {}});
      const std::string what = fmt::format("{} seed {}: {}", name, seed, o.mission.end_reason);
      ASSERT_EQ(o.mission.status, MissionStatus::kReached) << what;
      EXPECT_EQ(o.mission.docking, "docked") << what;
      EXPECT_LE(o.position_error, 1.0) << what;
      // The target is 0.002 rad (half the tracker's per-sample noise):
      // nearly every run (below); a rare one ends at 0.0021-0.0023 rad with its
      // 99 % bound inside (docs/control.md), hence the allowance.
      EXPECT_LE(o.heading_error, 0.0025) << what;
      EXPECT_GT(o.min_clearance, 0.0) << what;
      // Bounded by the docking timeout always; within 1.5 s of the planned end nearly always
      // (a second correction costs about 0.5 s).
      EXPECT_LE(o.mission.ended_t - o.planned_end, 3.0 + 0.05) << what;
      ++runs;
      in_time += o.mission.ended_t - o.planned_end <= 1.5;
      heading_in += o.heading_error <= 0.002;
    }
  }
  EXPECT_GE(heading_in, runs * 9 / 10) << heading_in << " of " << runs << " within 0.002 rad";
  EXPECT_GE(in_time, runs * 7 / 10) << in_time << " of " << runs << " within planned + 1.5 s";
}

TEST(DockingService, MissionToleranceIsUsedWhereGiven) {
  // A loose tolerance of the mission's own (VDA 5050's allowedDeviationXY) ends docking sooner.
  const Scene scene = load_test_scene("corridor");
  service::MissionRequest req{scene.goal, {}};
  req.position_tolerance = 10.0;
  req.heading_tolerance = 0.05;
  const Outcome o = dock(scene, 1, req);
  ASSERT_EQ(o.mission.status, MissionStatus::kReached) << o.mission.end_reason;
  EXPECT_DOUBLE_EQ(o.mission.position_tolerance_mm, 10.0);
  EXPECT_EQ(o.mission.docking_moves, 0);
  EXPECT_LE(o.position_error, 10.0);
  EXPECT_LE(o.mission.ended_t - o.planned_end, 0.6);
}

TEST(DockingService, BadMissionTolerancesAreRefused) {
  const Scene scene = load_test_scene("corridor");
  ServiceRig rig(scene, 1);
  rig.start();
  for (double bad : {0.0, -1.0, std::nan(""), HUGE_VAL}) {
    service::MissionRequest req{scene.goal, {}};
    req.position_tolerance = bad;
    const auto r = rig.svc().submit(req);
    EXPECT_EQ(r.kind, service::CommandResult::Kind::kInvalid) << bad;
    EXPECT_EQ(r.field, "position_tolerance");
  }
}

namespace {

/// A vehicle standing at `truth`: odometry every 40 ms that does not change,
/// tracker samples every 10 ms with Gaussian noise and, now and then, a reflection.
struct StillVehicle {
  Pose2 truth;
  double sigma = 1.0, sigma_phi = 0.005, reflection = 0.0;
  std::mt19937_64 rng{7};
  Pose2 odom{100, 200, 0.3};
  void feed(Docking& d, double t) {
    std::normal_distribution<double> n(0, 1);
    std::uniform_real_distribution<double> u(0, 1);
    if (std::lround(t * 100) % 4 == 0) d.odometry(t, odom);
    Pose2 s{truth.x + sigma * n(rng), truth.y + sigma * n(rng), truth.phi + sigma_phi * n(rng)};
    if (u(rng) < reflection) s.x += 80.0;
    d.sample(t - 0.02, s);
  }
};

}  // namespace

TEST(DockingAlone, AtTheGoalItAveragesAndDocksWithoutMoving) {
  for (int seed = 1; seed <= sweep(20); ++seed) {
    StillVehicle v{{500, 300, 1.0}};
    v.rng.seed(static_cast<std::uint64_t>(seed));
    v.reflection = 0.05;  // far more than the estimator's gate lets through
    Docking d({}, v.truth, 0.0);
    double t = 0;
    for (; t < 3.0 && !d.finished(); t += 0.01) {
      v.feed(d, t);
      const Twist2 c = d.tick(t);
      // The error is zero: at most a correction within the mean's uncertainty.
      ASSERT_LE(std::hypot(c.vx, c.vy), 10.0) << seed;
    }
    ASSERT_EQ(d.phase(), Docking::Phase::kDocked) << seed;
    const DockingEstimate& e = d.estimate();
    EXPECT_LE(e.position_bound, 0.8);
    // Reflections averaged in would shift the mean by 80 mm x 5 % = 4 mm.
    // The standard error comes from the scatter: 1 mm / sqrt(n) within a factor.
    EXPECT_NEAR(e.position_se * std::sqrt(static_cast<double>(e.samples)), 1.0, 0.35);
    EXPECT_LE((e.mean.position() - v.truth.position()).norm(), 0.8);
  }
}

TEST(DockingAlone, AnOffsetIsCorrectedByAMoveOfThatSize) {
  // The vehicle stands 2 mm beside the goal: the command's integral is the correction.
  const Pose2 goal{0, 0, 0};
  StillVehicle v{{0, -2.0, 0.0}};
  Docking d({}, goal, 0.0);
  Vec2 moved{};
  double t = 0;
  for (; t < 3.0 && d.estimate().moves == 0; t += 0.01) {
    v.feed(d, t);
    const Twist2 c = d.tick(t);
    moved += Vec2{c.vx, c.vy} * 0.01;
  }
  for (; d.phase() == Docking::Phase::kMoving && t < 4.0; t += 0.01) {
    const Twist2 c = d.tick(t);
    moved += Vec2{c.vx, c.vy} * 0.01;
  }
  ASSERT_EQ(d.estimate().moves, 1);
  EXPECT_NEAR(moved.x, 0.0, 0.7);
  EXPECT_NEAR(moved.y, 2.0, 0.7);  // within the mean's uncertainty after 20 samples
}

TEST(DockingAlone, NoSamplesTimesOutWithANamedPhase) {
  Docking d({}, {0, 0, 0}, 0.0);
  for (double t = 0; t < 5.0 && !d.finished(); t += 0.01) d.odometry(t, {});
  for (double t = 0; t < 5.0 && !d.finished(); t += 0.01) d.tick(t);
  EXPECT_EQ(d.phase(), Docking::Phase::kTimedOut);
  EXPECT_STREQ(docking_phase_name(d.phase()), "timed_out");
}
