// The mission engine driven in lockstep with the simulated lab on one thread
// (no service loop, no timing): deterministic per seed, so that decisions can
// be replayed and compared exactly, and inputs the simulation never produces
// (tracker garbage) can be fed in.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <functional>

#include "service/engine.hpp"
#include "service_rig.hpp"
#include "sim/sim_backend.hpp"

using namespace mecanum;
using namespace mecanum::testing;
using service::Mode;

namespace {

struct Lockstep {
  sim::SimBackend sim;
  service::MissionEngine engine;
  std::vector<service::TickRecord> log;
  Lockstep(const Scene& scene, std::uint64_t seed)
      : sim(scene,
            [&] {
              sim::WorldConfig w;
              w.seed = seed;
              return w;
            }(),
            1e9),
        engine(scene, service::EngineConfig{}, /*inline_planning=*/true) {}

  /// Runs ticks for `seconds` of simulated time; `edit` may change the input.
  void run(double seconds, const std::function<void(service::TickInput&)>& edit = {}) {
    const std::atomic<bool> never{false};
    const double end = sim.now() + seconds;
    while (sim.now() < end) {
      sim.wait_until(sim.now() + 0.01, never);
      service::TickInput in;
      in.t = sim.now();
      in.tracker = sim.tracker();
      in.link_bytes = sim.receive();
      if (edit) edit(in);
      sim.send(engine.tick(in));
      log.push_back(engine.last_record());
    }
  }
  void start() {
    for (int i = 0; i < 300 && !engine.ready(); ++i) run(0.01);
    ASSERT_TRUE(engine.ready()) << engine.startup_status(sim.now());
  }
};

}  // namespace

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
  EXPECT_LT(std::hypot(l.sim.world().vehicle().body_twist().vx,
                       l.sim.world().vehicle().body_twist().vy),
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
