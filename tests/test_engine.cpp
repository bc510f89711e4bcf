// The mission engine driven in lockstep with the simulated lab on one thread
// (no service loop, no timing): deterministic per seed, so that decisions can
// be replayed and compared exactly, and inputs the simulation never produces
// (tracker garbage) can be fed in.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <functional>

#include <fmt/format.h>

#include "lockstep.hpp"
#include "service/engine.hpp"
#include "service_rig.hpp"
#include "sim/sim_backend.hpp"

using namespace mecanum;
using namespace mecanum::testing;
using service::Mode;

TEST(Engine, SameSeedSameDecisions) {
  const Scene scene = load_test_scene("demo-hall");
  std::vector<service::TickRecord> logs[2];
  for (auto& out : logs) {
    Lockstep l(scene, 7);
    l.start();
    ASSERT_TRUE(l.engine.submit({scene.goal, {}}, l.sim.now()).ok());
    l.run(40);
    ASSERT_EQ(l.engine.state().mission->status, service::MissionStatus::kReached);
    out = l.log;
  }
  ASSERT_EQ(logs[0].size(), logs[1].size());
  for (std::size_t i = 0; i < logs[0].size(); ++i) {
    ASSERT_EQ(logs[0][i].estimate.x, logs[1][i].estimate.x) << i;
    ASSERT_EQ(logs[0][i].command.vy, logs[1][i].command.vy) << i;
  }
}

TEST(Engine, TrackerGarbageStopsAtOnceWithANamedFault) {
  const Scene scene = load_test_scene("demo-hall");
  Lockstep l(scene, 3);
  l.start();
  ASSERT_TRUE(l.engine.submit({scene.goal, {}}, l.sim.now()).ok());
  l.run(3);
  ASSERT_EQ(l.engine.state().mode, Mode::kMoving);
  l.run(0.01, [](service::TickInput& in) {
    service::TrackerReading r;
    r.kind = service::TrackerReading::Kind::kGarbage;
    r.t_receive = in.t;
    r.message = "not JSON";
    in.tracker = r;
  });
  EXPECT_EQ(l.engine.state().mode, Mode::kFault);
  ASSERT_FALSE(l.engine.state().errors.empty());
  EXPECT_EQ(l.engine.state().errors.front().code, service::FaultCode::kTrackerGarbage);
  l.run(1.5);
  EXPECT_LT(
      std::hypot(l.sim.world().vehicle().body_twist().vx, l.sim.world().vehicle().body_twist().vy),
      1.0);
}

TEST(Engine, TrackerErrorStatusesAreDropoutsNotFaults) {
  // A tracker answering HTTP 500 for 0.2 s (less than the bridge time) is bridged.
  const Scene scene = load_test_scene("demo-hall");
  Lockstep l(scene, 4);
  l.start();
  ASSERT_TRUE(l.engine.submit({scene.goal, {}}, l.sim.now()).ok());
  l.run(3);
  l.run(0.2, [](service::TickInput& in) {
    if (!in.tracker) return;
    in.tracker->kind = service::TrackerReading::Kind::kDropout;
    in.tracker->message = "HTTP 500";
  });
  EXPECT_EQ(l.engine.state().mode, Mode::kMoving);
  l.run(40);
  EXPECT_EQ(l.engine.state().mission->status, service::MissionStatus::kReached);
}

TEST(Engine, OutlierBurstIsRejectedAndTheMissionCompletes) {
  const Scene scene = load_test_scene("demo-hall");
  for (std::uint64_t seed : {1, 2, 3}) {
    Lockstep l(scene, seed);
    l.start();
    ASSERT_TRUE(l.engine.submit({scene.goal, {}}, l.sim.now()).ok());
    l.run(4);
    l.sim.world().set_tracker_outliers(0.2);
    l.run(1.0);
    l.sim.world().set_tracker_outliers(0.005);
    l.run(40);
    EXPECT_EQ(l.engine.state().mission->status, service::MissionStatus::kReached) << seed;
    EXPECT_GT(l.engine.state().tracker.rejected, 5) << seed;
    const Pose2 truth = l.sim.world().vehicle().pose();
    EXPECT_LE((truth.position() - scene.goal.position()).norm(), 5.0) << seed;
  }
}

TEST(Engine, StartUpWaitsForTheFirmwareAndTheTracker) {
  const Scene scene = load_test_scene("demo-hall");
  Lockstep l(scene, 1);
  l.sim.world().set_tracker_blind(true);
  l.run(1.0);
  EXPECT_FALSE(l.engine.ready());
  EXPECT_NE(l.engine.startup_status(l.sim.now()).find("tracker"), std::string::npos);
  const auto r = l.engine.submit({scene.goal, {}}, l.sim.now());
  EXPECT_EQ(r.kind, service::CommandResult::Kind::kUnavailable);
  l.sim.world().set_tracker_blind(false);
  l.start();
  const Pose2 truth = l.sim.world().vehicle().pose();
  EXPECT_LE((l.engine.state().pose.position() - truth.position()).norm(), 3.0);
}

// A consistent reflection (the tracker reports the vehicle 80 or 150 mm off for
// 0.1, 0.3 or 1 s) is never followed: the true vehicle stays within 10 mm of
// its reference throughout. Short ones are bridged and the mission completes;
// long ones end in a named fault (the tracker disagrees with the wheels) and
// a stop — never in the vehicle steered off its path.
TEST(Engine, ReflectionsAreNeverFollowed) {
  const Scene scene = load_test_scene("demo-hall");
  for (std::uint64_t seed : {1, 2}) {
    for (double size : {80.0, 150.0}) {
      for (double length : {0.1, 0.3, 1.0}) {
        for (double onset : {2.0, 5.5}) {
          Lockstep l(scene, seed);
          l.start();
          const double t0 = l.sim.now();
          l.sim.world().set_tracker_offset(t0 + onset, t0 + onset + length,
                                           {0.6 * size, 0.8 * size});
          ASSERT_TRUE(l.engine.submit({scene.goal, {}}, t0).ok());
          l.run(40);
          const std::string what =
              fmt::format("seed {} {} mm for {} s at {} s", seed, size, length, onset);
          double worst = 0;
          for (std::size_t i = 0; i < l.log.size(); ++i)
            if (l.log[i].mode == Mode::kMoving)
              worst =
                  std::max(worst, (l.truth[i].position() - l.log[i].reference.position()).norm());
          EXPECT_LT(worst, 10.0) << what;
          const auto& st = l.engine.state();
          if (st.mission->status == service::MissionStatus::kReached) {
            EXPECT_LE((l.truth.back().position() - scene.goal.position()).norm(), 5.0) << what;
          } else {
            ASSERT_EQ(st.mode, Mode::kFault) << what;
            const auto code = st.errors.front().code;
            EXPECT_TRUE(code == service::FaultCode::kTrackerDisagreement ||
                        code == service::FaultCode::kPoseLost)
                << what << ": " << st.errors.front().message;
            EXPECT_LT(std::hypot(l.sim.world().vehicle().body_twist().vx,
                                 l.sim.world().vehicle().body_twist().vy),
                      1.0)
                << what;
          }
          if (length <= 0.1) {
            EXPECT_EQ(st.mission->status, service::MissionStatus::kReached) << what;
          }
        }
      }
    }
  }
}

// No mission drives for ever (EngineConfig::mission_time_limit, `--time-limit`): past its
// bound it fails "timed out" after a controlled stop, time paused by the operator not
// counted, and the next mission is taken as usual.
TEST(Engine, AMissionPastItsTimeLimitEndsWithAControlledStopPausesNotCounted) {
  const Scene scene = load_test_scene("demo-hall");  // its mission takes ~30 s
  service::EngineConfig cfg;
  cfg.mission_time_limit = 6.0;
  Lockstep l(scene, 4, cfg);
  l.start();
  ASSERT_TRUE(l.engine.submit({scene.goal, {}}, l.sim.now()).ok());
  l.run(2.0);
  ASSERT_TRUE(l.engine.pause(l.sim.now()).ok());
  l.run(10.0);  // paused: 2 s of the 6 counted
  const auto& m = l.engine.state().mission;
  ASSERT_TRUE(m && !m->ended());
  ASSERT_TRUE(l.engine.resume(l.sim.now()).ok());
  const double resumed = l.sim.now();
  for (int i = 0; i < 1000 && !m->ended(); ++i) l.run(0.01);
  ASSERT_TRUE(m->ended());
  EXPECT_EQ(m->status, service::MissionStatus::kFailed);
  EXPECT_EQ(m->end_reason, "failed: timed out: not reached within 6 s");
  // 4 s after the resume (a tick's rounding either side).
  EXPECT_NEAR(m->ended_t - resumed, 4.0, 0.05);
  EXPECT_GT(l.truth_speed.back(), 50.0) << "it was driving when the time ran out";
  l.run(3.0);  // braked along its path at the scene's limits (200 mm/s at 150 mm/s^2: 1.3 s)
  EXPECT_LT(l.truth_speed.back(), 1.0);
  EXPECT_EQ(l.engine.state().mode, Mode::kIdle);
  EXPECT_TRUE(l.engine.state().errors.empty()) << "a time-out is no fault";
  // The next mission is taken and has its own bound, also one that replaces another while
  // it drives: 4 s of each, 8 s in all, neither past its 6.
  ASSERT_TRUE(l.engine.submit({scene.start, {}}, l.sim.now()).ok());
  l.run(4.0);
  EXPECT_EQ(l.engine.state().mode, Mode::kMoving);
  ASSERT_TRUE(l.engine.submit({scene.goal, {}}, l.sim.now()).ok());
  l.run(4.0);
  const auto& replacing = l.engine.state().mission;
  ASSERT_TRUE(replacing);
  EXPECT_FALSE(replacing->ended()) << replacing->end_reason;
  EXPECT_EQ(l.engine.state().mode, Mode::kMoving);
}
