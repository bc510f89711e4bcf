#include <gtest/gtest.h>

#include <algorithm>

#include "protocol.h"
#include "runtime/lockstep_run.hpp"
#include "runtime/vehicle_command.hpp"

using namespace mecanum;

namespace {

Scene scene(const char* name) {
  auto s = load_scene(std::string(MECANUM_SOURCE_DIR) + "/scenes/" + name + ".yaml");
  EXPECT_TRUE(s) << s.error();
  return *s;
}

RunResult run(const Scene& s, std::uint64_t seed,
              const std::function<void(double, sim::LockstepWorld&)>& fault = {},
              const char* planner = "visibility") {
  sim::WorldConfig cfg;  // the default noise model
  cfg.seed = seed;
  sim::LockstepWorld world(s, cfg);
  RunOptions o;
  o.planner.planner = planner;
  o.planner.seed = seed;
  return run_lockstep(world, o, fault);
}

void expect_good_run(const RunResult& r, const std::string& what) {
  ASSERT_EQ(r.status, DriveStatus::kReached) << what << ": " << r.message;
  EXPECT_LE(r.metrics.final_position_error_mm, 5.0) << what;  // of the true pose
  EXPECT_LE(r.metrics.final_heading_error_rad, 0.01) << what;
  EXPECT_LE(r.metrics.rms_tracking_error_mm, 10.0) << what;
  EXPECT_GT(r.metrics.min_clearance_mm, 0.0)
      << what << ": the true pose touched an inflated obstacle";
  EXPECT_LE(r.metrics.duration_s, r.metrics.planned_duration_s + 2.0) << what;
}

}  // namespace

TEST(VehicleCommand, BuildsChecksummedLinesTheFirmwareAccepts) {
  for (const Twist2 t : {Twist2{100, 0, 0}, Twist2{-12.34, 56.7, -0.5}, Twist2{9999, -9999, 500}}) {
    const std::string line = velocity_command(t);
    ASSERT_NE(line.find('*'), std::string::npos);
    mecanum_fw::Command c;
    ASSERT_EQ(mecanum_fw::parse_line(line.data(), static_cast<uint8_t>(line.size()), c), 0) << line;
    EXPECT_EQ(c.type, mecanum_fw::CommandType::kVelocity);
    EXPECT_NEAR(c.a, std::clamp(t.vx, -5000.0, 5000.0), 0.051) << line;
    EXPECT_NEAR(c.b, std::clamp(t.vy, -5000.0, 5000.0), 0.051);
    EXPECT_NEAR(c.c, std::clamp(t.omega, -100.0, 100.0), 1e-4);
  }
  EXPECT_EQ(velocity_command({100, 0, 0}), "V 100.0 0.0 0.0000*69");
}

TEST(Runtime, DemoSceneWithTheDefaultNoiseModel) {
  const RunResult r = run(scene("demo-hall"), 1);
  expect_good_run(r, "demo-hall");
  EXPECT_GT(r.metrics.tracker_dropouts, 0);  // the noise model was really on
}

TEST(Runtime, OtherScenesAndSeeds) {
  for (const char* name : {"thesis-lab", "corridor", "warehouse", "demo-hall"})
    for (std::uint64_t seed : {2, 3}) expect_good_run(run(scene(name), seed), name);
  expect_good_run(run(scene("demo-hall"), 4, {}, "rrt-connect"), "demo-hall with rrt-connect");
}

TEST(Runtime, SameSeedSameRun) {
  const RunResult a = run(scene("thesis-lab"), 9), b = run(scene("thesis-lab"), 9);
  ASSERT_EQ(a.log.size(), b.log.size());
  EXPECT_EQ(a.log.back().truth, b.log.back().truth);
}

TEST(RuntimeFaults, TrackerStopsAnswering) {
  const RunResult r = run(scene("demo-hall"), 3, [](double t, sim::LockstepWorld& w) {
    if (t > 5.0) w.set_tracker_blind(true);
  });
  EXPECT_EQ(r.status, DriveStatus::kPoseLost) << r.message;
  EXPECT_NE(r.message.find("no valid tracker pose"), std::string::npos);
}

TEST(RuntimeFaults, LinkGoesSilent) {
  const RunResult r = run(scene("demo-hall"), 4, [](double t, sim::LockstepWorld& w) {
    if (t > 5.0) w.set_link({57600, 0.01, 0.03, 1.0, 0.0});  // every byte lost from now on
  });
  EXPECT_EQ(r.status, DriveStatus::kLinkLost) << r.message;
}

TEST(RuntimeFaults, OutlierBurstIsRejectedAndTheRunCompletes) {
  const RunResult r = run(scene("thesis-lab"), 5, [](double t, sim::LockstepWorld& w) {
    w.set_tracker_outliers(t > 2.0 && t < 2.1 ? 1.0 : 0.005);  // 100 ms of nothing but reflections
  });
  expect_good_run(r, "outlier burst");
  EXPECT_GE(r.metrics.tracker_outliers, 5);
}

TEST(RuntimeFaults, BlockedVehicleStopsOnDeviation) {
  Scene s = scene("demo-hall");
  const RunResult r = run(s, 6, [](double t, sim::LockstepWorld& w) {
    if (t > 4.0) w.block_vehicle();
  });
  EXPECT_EQ(r.status, DriveStatus::kDeviation) << r.message;
}

TEST(DriveLoop, GarbageFromTheTrackerStopsAtOnce) {
  auto traj = plan_trajectory({{0, 0, 0}, {}, {1000, 0, 0}, {}});
  ASSERT_TRUE(traj);
  DriveLoop loop(*traj, {1000, 0, 0}, DriveConfig{}, 0.0, {0, 0, 0});
  DriveInput in;
  in.t = 0.01;
  in.last_reply_t = 0.01;
  EXPECT_EQ(loop.tick(in).status, DriveStatus::kRunning);
  in.t = 0.02;
  in.tracker_garbage = true;
  const DriveOutput out = loop.tick(in);
  EXPECT_EQ(out.status, DriveStatus::kTrackerGarbage);
  EXPECT_EQ(out.command, Twist2{});
  in.tracker_garbage = false;
  in.t = 0.03;
  EXPECT_EQ(loop.tick(in).status, DriveStatus::kTrackerGarbage);  // stays stopped
  EXPECT_EQ(drive_status_exit_code(DriveStatus::kTrackerGarbage), 5);
}
