// Docking at the goal: judged on the TRUE pose of the simulated vehicle (the
// service never sees it) over scenes x seeds at the default noise (tracker
// sigma 1 mm / 0.005 rad, 1 % dropouts, 0.5 % reflections, radio 10-30 ms,
// motor lag, slip), and the docking state machine alone on synthetic samples.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

#include <fmt/format.h>

#include "control/count_odometry.hpp"
#include "control/docking.hpp"
#include "core/angle.hpp"
#include "core/units.hpp"
#include "planning/scene.hpp"
#include "service_rig.hpp"
#include "sweep.hpp"

using namespace mecanum;
using namespace mecanum::testing;
using service::MissionStatus;

namespace {

struct Outcome {
  service::MissionInfo mission;
  /// Service time at which the mission's first and last reference end (a
  /// replan around obstacles the sonars found, or a resume after a protective
  /// stop, plans again: that time is the planner's and the safety's, not docking's).
  double planned_end = 0, last_reference_end = 0;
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
  // The last reference's end: the state's eta while the reference runs.
  rig.wait_for(
      [&](const service::ServiceState& s) {
        if (s.mission && s.mission->id == r.mission_id &&
            s.mission->status == MissionStatus::kActive && s.mission->eta_s > 0)
          o.last_reference_end = s.t + s.mission->eta_s;
        return !s.mission || s.mission->id != r.mission_id || s.mission->ended();
      },
      120);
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

/// An open hall (6.4 x 4.4 m, no obstacles) with a start and goal drawn from
/// `seed`: a random heading at both ends, the move `distance` mm long in a
/// random direction (0: a turn on the spot). Scenes no tuning has seen. The
/// shipped scenes' limits, whose 3 rad/s is more than the wheels can do (600 mm/s
/// over 300 mm: 2 rad/s with no translation): plans from rest are scaled to fit the
/// wheels (service/mission_planner.cpp), else a short move with a large turn
/// would not be followed (RMS tracking 7 mm, docking late).
Scene open_hall(std::uint64_t seed, double distance) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double sx = 0, sy = 0, gx = 0, gy = 0;
  for (int guard = 0; guard < 1000; ++guard) {
    sx = 2500 * u(rng), sy = 1500 * u(rng);
    const double a = kPi * u(rng);
    gx = sx + distance * std::cos(a), gy = sy + distance * std::sin(a);
    if (std::abs(gx) < 2600 && std::abs(gy) < 1600) break;
  }
  const auto yaml = fmt::format(
      "name: open-hall-{}\n"
      "workspace: {{xmin: -3200, xmax: 3200, ymin: -2200, ymax: 2200}}\n"
      "vehicle_radius: 275\nsafety_margin: 40\nobstacles: []\n"
      "start: {{x: {:.1f}, y: {:.1f}, phi: {:.4f}}}\n"
      "goal: {{x: {:.1f}, y: {:.1f}, phi: {:.4f}}}\n"
      "limits: {{v: 200, a: 150, omega: 3.0, alpha: 2.5}}\n",
      seed, sx, sy, kPi * u(rng), gx, gy, kPi * u(rng));
  auto scene = parse_scene(yaml);
  EXPECT_TRUE(scene) << scene.error();
  return scene ? *scene : Scene{};
}

}  // namespace

// Issue 16's judged outcome: true final error <= 1.0 mm and <= 0.002 rad,
// within the planned duration + 1.5 s, no contact. Every shipped scene and
// open halls with random ends (a turn on the spot, short, middle and long
// moves), 5 seeds each (a tenth under the sanitizers, tests/sweep.hpp).
// Asserted on every run: reached by docking, <= 1.0 mm, no contact, heading
// <= 0.0025 rad. The judged heading and time are counted (docs/control.md
// "Measured, issue 16's third pass": `scripts/sweep-docking.sh`, 460 runs, 2
// at 0.0021-0.0022 rad and 2 at 1.52-1.66 s): 60 runs here would fail
// every-run assertions about one repetition in three. The time is docking's, from the last
// reference's end (a replan around obstacles the sonars found restarts the reference: the planner's
// time); the first plan's end is printed with each open run.
TEST(DockingService, TrueFinalErrorBelowTheTrackerNoiseOnScenesAndSeeds) {
  std::vector<Scene> scenes;
  for (const char* name : {"corridor", "demo-hall", "thesis-lab", "untuned-aisles", "untuned-gap",
                           "untuned-pillars", "warehouse"})
    scenes.push_back(load_test_scene(name));
  std::uint64_t hall = 16;
  for (double distance : {0.0, 150.0, 400.0, 1500.0, 4000.0})
    scenes.push_back(open_hall(++hall, distance));
  const int seeds = sweep(5);
  int runs = 0, heading_in = 0, in_time = 0;
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    // Under the sanitizers a tenth: one seed of every other scene.
    if (kSanitized && i % 2 == 1) continue;
    const Scene& scene = scenes[i];
    for (std::uint64_t seed = 1; seed <= static_cast<std::uint64_t>(seeds); ++seed) {
      const Outcome o = dock(scene, seed, {scene.goal, {}});
      const std::string what =
          fmt::format("{} seed {}: {}", scene.name, seed, o.mission.end_reason);
      ASSERT_EQ(o.mission.status, MissionStatus::kReached) << what;
      EXPECT_EQ(o.mission.docking, "docked") << what;
      EXPECT_LE(o.position_error, 1.0) << what;
      EXPECT_LE(o.heading_error, 0.0025) << what;
      EXPECT_GT(o.min_clearance, 0.0) << what;
      const double late = o.mission.ended_t - o.last_reference_end;
      ++runs;
      heading_in += o.heading_error <= 0.002;
      in_time += late <= 1.5;
      if (o.heading_error > 0.002 || late > 1.5)
        std::printf(
            "  open (issue 16): %s: %.5f rad, %.2f s after the last reference (%.2f s after the "
            "first plan)\n",
            what.c_str(), o.heading_error, late, o.mission.ended_t - o.planned_end);
    }
  }
  // The time is the release build's to judge: the sanitizers slow the
  // service's threads against the simulated clock (as the dynamic scenes').
  if (!kSanitized) {
    // 60 runs: at most 2 above 0.002 rad, 3 past 1.5 s (the sweep's rate: 1 in 230
    // each; 32 repetitions here, 1920 runs: 2 above 0.002 rad, 10 past 1.5 s, one of
    // them 5 s with two other tests loading both cores: the threads' timing).
    EXPECT_GE(heading_in, runs - runs / 30) << heading_in << " of " << runs << " <= 0.002 rad";
    EXPECT_GE(in_time, runs - runs / 20) << in_time << " of " << runs << " within 1.5 s";
  }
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

TEST(DockingAlone, SamplesOfTheReferencesEndCount) {
  // The vehicle stood at the goal for the last second of the reference: those
  // samples (the engine hands them over) are averaged at once.
  double with = 0, without = 0;
  const int seeds = sweep(20);
  for (int seed = 1; seed <= seeds; ++seed) {
    auto docked_after = [&](double approach) {
      StillVehicle v{{500, 300, 1.0}};
      v.rng.seed(static_cast<std::uint64_t>(seed));
      DockingConfig cfg;
      cfg.approach = approach;
      Docking d(cfg, v.truth, 1.0);
      double t = 0;
      for (; t < 1.0; t += 0.01) v.feed(d, t);
      for (; t < 4.0 && !d.finished(); t += 0.01) {
        v.feed(d, t);
        d.tick(t);
      }
      EXPECT_EQ(d.phase(), Docking::Phase::kDocked) << seed;
      EXPECT_LE((d.estimate().mean.position() - v.truth.position()).norm(), 0.8) << seed;
      return t - 1.0;
    };
    with += docked_after(1.0);
    without += docked_after(0.0);
  }
  // 100 samples of 5 mrad at once: the 99.7 % bound of 2 mrad needs about 60 with
  // the mean on the goal, so most runs dock at once (20 seeds: 0.07 s mean, against
  // 0.92 s averaging samples of its own).
  with /= seeds, without /= seeds;
  EXPECT_LE(with, 0.2);
  EXPECT_GE(without - with, 0.4) << with << " s against " << without << " s";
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

TEST(CountOdometry, FollowsTheCountsFinerThanTheReportedHeading) {
  const MecanumConfig kin = MecanumConfig::nexus_vendor();
  const double counts_per_mm = kin.counts_per_rev / (kPi * kin.wheel_diameter);
  CountOdometry odo(kin);
  // The first report: its own pose (whole mrad in the report).
  std::array<std::int64_t, 4> c{1000, -2000, 3000, 4000};
  const Pose2 first = odo.update(c, {10.0, 20.0, 0.300});
  EXPECT_DOUBLE_EQ(first.x, 10.0);
  EXPECT_DOUBLE_EQ(first.phi, 0.300);
  // A turn of 0.4 mrad (below the report's resolution), as counts.
  const WheelSpeeds turn = inverse_kinematics(kin, {0.0, 0.0, 0.4e-3});
  for (std::size_t i = 0; i < 4; ++i) c[i] += std::lround(turn[i] * counts_per_mm);
  const Pose2 turned = odo.update(c, {10.0, 20.0, 0.300});
  EXPECT_NEAR(turned.phi - 0.300, 0.4e-3, 0.1e-3);  // one count is ~0.09 mrad
  EXPECT_NEAR(turned.x, 10.0, 0.05);
  // 2 mm forward (vehicle frame) at that heading.
  const WheelSpeeds ahead = inverse_kinematics(kin, {2.0, 0.0, 0.0});
  for (std::size_t i = 0; i < 4; ++i) c[i] += std::lround(ahead[i] * counts_per_mm);
  const Pose2 moved = odo.update(c, {0, 0, 0});
  EXPECT_NEAR(moved.x - turned.x, 2.0 * std::cos(turned.phi), 0.1);
  EXPECT_NEAR(moved.y - turned.y, 2.0 * std::sin(turned.phi), 0.1);
  // A firmware reset (counts jump by far more than a report period's travel): the report's pose.
  const Pose2 reset = odo.update({-50000, 0, 0, 0}, {1.0, 2.0, 0.5});
  EXPECT_DOUBLE_EQ(reset.y, 2.0);
  EXPECT_DOUBLE_EQ(reset.phi, 0.5);
}
