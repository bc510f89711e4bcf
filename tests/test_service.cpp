// The vehicle service on the simulated lab: missions, replanning while moving,
// pause / resume / cancel, E-stop and unlock, faults — each judged on the
// physical outcome (the true pose and motion, the firmware's own state).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include <fmt/format.h>

#include "core/angle.hpp"
#include "service/session_report.hpp"
#include "service_rig.hpp"

using namespace mecanum;
using namespace mecanum::testing;
using service::MissionStatus;
using service::Mode;

namespace {

service::MissionRequest to(const Pose2& goal, std::vector<Vec2> via = {}) {
  return {goal, std::move(via)};
}

double true_speed(const TruthSample& s) {
  return std::hypot(s.twist.vx, s.twist.vy);
}

/// Distance from p to the polyline.
double distance_to(const std::vector<Vec2>& line, Vec2 p) {
  double best = 1e300;
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const Vec2 a = line[i], d = line[i + 1] - a;
    const double l2 = d.x * d.x + d.y * d.y;
    const double u = l2 > 0 ? std::clamp(((p - a).x * d.x + (p - a).y * d.y) / l2, 0.0, 1.0) : 0.0;
    best = std::min(best, (p - (a + d * u)).norm());
  }
  return best;
}

void expect_reached(ServiceRig& rig, const service::MissionInfo& m, const std::string& what) {
  ASSERT_EQ(m.status, MissionStatus::kReached) << what << ": " << m.end_reason;
  const TruthSample t = rig.last_truth();
  EXPECT_LE((t.pose.position() - m.goal.position()).norm(), 5.0) << what;
  EXPECT_LE(std::abs(angle_diff(t.pose.phi, m.goal.phi)), 0.01) << what;
}

}  // namespace

class ServiceScene : public ::testing::TestWithParam<const char*> {};

TEST_P(ServiceScene, ReachesTheGoalWithoutContactOnEverySeed) {
  const char* name = GetParam();
  const Scene scene = load_test_scene(name);
  const auto outline = ConfigurationSpace::vehicle_outline(scene);
  for (std::uint64_t seed : {1, 2, 3}) {
    ServiceRig rig(scene, seed);
    rig.start();
    const auto r = rig.svc().submit(to(scene.goal));
    ASSERT_TRUE(r.ok()) << r.message;
    const auto m = rig.wait_mission(r.mission_id);
    expect_reached(rig, m, fmt::format("{} seed {}", name, seed));
    for (const auto& s : rig.truth())
      ASSERT_GT(outline.clearance(s.pose.position()), 0.0) << name << " seed " << seed;
  }
}

INSTANTIATE_TEST_SUITE_P(Shipped, ServiceScene,
                         ::testing::Values("demo-hall", "corridor", "warehouse", "thesis-lab"),
                         [](const auto& i) {
                           std::string n = i.param;
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

// `mecanum sim` holds its clock while idle (ServiceConfig::hold_while_idle): the mission starts
// the tick after start-up however late the script sends it, so a run against a scene's moving
// obstacles repeats (before, a mission began 0.1-2.9 s into the run, as the threads were
// scheduled, and met a different scene). The script's lateness is the input here.
TEST(Service, AScriptedSimulationHoldsItsClockUntilTheScriptsNextCommand) {
  const Scene scene = load_test_scene("demo-hall");
  service::ServiceConfig cfg;
  cfg.hold_while_idle = true;
  std::vector<service::MissionInfo> runs;
  for (int late_ms : {0, 100}) {
    ServiceRig rig(scene, 1, false, 1e9, cfg);
    rig.start();
    const double ready_t = rig.state()->t;
    std::this_thread::sleep_for(std::chrono::milliseconds(late_ms));
    EXPECT_EQ(rig.state()->t, ready_t) << "late by " << late_ms << " ms";
    const auto r = rig.svc().submit(to(scene.goal));
    ASSERT_TRUE(r.ok()) << r.message;
    const auto m = rig.wait_mission(r.mission_id);
    expect_reached(rig, m, fmt::format("late by {} ms", late_ms));
    EXPECT_LE(m.started_t, ready_t + 0.015) << "late by " << late_ms << " ms";
    // The true vehicle stood still until then.
    for (const auto& s : rig.truth()) {
      if (s.t < m.started_t) {
        EXPECT_LT(true_speed(s), 1.0) << "t " << s.t;
      }
    }
    // Idle again after the mission: the clock stands until the next command (here: none).
    const double end_t = rig.state()->t;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    EXPECT_EQ(rig.state()->t, end_t);
    runs.push_back(m);
  }
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].started_t, runs[1].started_t);
  EXPECT_NEAR(runs[0].ended_t, runs[1].ended_t, 0.011);  // one tick
}

TEST(Service, NewGoalWhileMovingIsTakenWithoutSlowingDown) {
  const Scene scene = load_test_scene("demo-hall");
  for (std::uint64_t seed : {1, 2, 3, 4}) {
    ServiceRig rig(scene, seed);
    rig.start();
    const auto first = rig.svc().submit(to(scene.goal));
    ASSERT_TRUE(first.ok());
    // Switch at cruise speed, somewhere along the first leg.
    ASSERT_TRUE(rig.wait_for(
        [](const service::ServiceState& s) { return s.mode == Mode::kMoving && s.speed > 190; },
        30));
    const double t_switch = rig.state()->t;
    const Pose2 second_goal{-1500, 1100, -1.0};
    const auto second = rig.svc().submit(to(second_goal));
    ASSERT_TRUE(second.ok()) << second.message;
    const auto m = rig.wait_mission(second.mission_id);
    expect_reached(rig, m, fmt::format("seed {}", seed));
    EXPECT_GE(m.replans, 1);
    // Around the switch (0.5 s either side) the true speed never fell below
    // 20 % of the cruise speed.
    double slowest = 1e9;
    for (const auto& s : rig.truth())
      if (std::abs(s.t - t_switch) <= 0.5) slowest = std::min(slowest, true_speed(s));
    EXPECT_GE(slowest, 0.2 * scene.limits.v) << "seed " << seed;
  }
}

TEST(Service, PauseStopsOnThePathAndResumeFollowsIt) {
  const Scene scene = load_test_scene("demo-hall");
  for (std::uint64_t seed : {1, 2, 3}) {
    ServiceRig rig(scene, seed);
    rig.start();
    const auto r = rig.svc().submit(to(scene.goal));
    ASSERT_TRUE(r.ok());
    ASSERT_TRUE(rig.wait_for(
        [](const service::ServiceState& s) { return s.mode == Mode::kMoving && s.speed > 190; },
        30));
    const std::vector<Vec2> path = rig.state()->trajectory;  // the geometry being followed
    const double v = rig.state()->speed;
    const double t_pause = rig.state()->t;
    ASSERT_TRUE(rig.svc().pause().ok());
    EXPECT_EQ(rig.state()->mode, Mode::kPaused);
    // At rest within v/a + 0.3 s, and it stays at rest while paused.
    const double bound = v / scene.limits.a + 0.3;
    ASSERT_TRUE(
        rig.wait_for([&](const service::ServiceState& s) { return s.t > t_pause + 2.5; }, 5));
    double rest_from = 1e9;
    // "At rest": below 5 % of the cruise speed (what remains is the
    // controller settling the last millimetres).
    for (const auto& s : rig.truth())
      if (s.t >= t_pause && true_speed(s) < 10.0 && rest_from > 1e8) rest_from = s.t;
    for (const auto& s : rig.truth()) {
      if (s.t >= rest_from) {
        ASSERT_LT(true_speed(s), 10.0) << "moved again while paused";
      }
    }
    EXPECT_LE(rest_from - t_pause, bound) << "seed " << seed;
    ASSERT_TRUE(rig.svc().resume().ok());
    const auto m = rig.wait_mission(r.mission_id);
    expect_reached(rig, m, fmt::format("seed {}", seed));
    // From the pause to the goal the true vehicle stayed on the old path.
    double worst = 0, worst_t = 0;
    for (const auto& s : rig.truth())
      if (s.t >= t_pause && distance_to(path, s.pose.position()) > worst) {
        worst = distance_to(path, s.pose.position());
        worst_t = s.t;
      }
    EXPECT_LE(worst, 10.0) << "seed " << seed << " at t " << worst_t;
  }
}

TEST(Service, CancelStopsAndEndsTheMission) {
  const Scene scene = load_test_scene("demo-hall");
  ServiceRig rig(scene, 5);
  rig.start();
  const auto r = rig.svc().submit(to(scene.goal));
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(rig.wait_for([](const service::ServiceState& s) { return s.speed > 150; }, 30));
  ASSERT_TRUE(rig.svc().cancel().ok());
  const auto m = rig.wait_mission(r.mission_id, 1);
  EXPECT_EQ(m.status, MissionStatus::kCancelled);
  ASSERT_TRUE(
      rig.wait_for([](const service::ServiceState& s) { return s.mode == Mode::kIdle; }, 5));
  ASSERT_TRUE(rig.wait_for([&](const service::ServiceState& s) { return s.t > m.ended_t + 2; }, 5));
  EXPECT_LT(true_speed(rig.last_truth()), 1.0);
  EXPECT_NE(rig.last_truth().firmware, mecanum_fw::State::kAlarm);
}

TEST(Service, EstopLatchesUntilUnlockThenMissionsWorkAgain) {
  const Scene scene = load_test_scene("demo-hall");
  ServiceRig rig(scene, 2);
  rig.start();
  const auto r = rig.svc().submit(to(scene.goal));
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(rig.wait_for([](const service::ServiceState& s) { return s.speed > 150; }, 30));
  ASSERT_TRUE(rig.svc().estop().ok());
  ASSERT_TRUE(rig.wait_for(
      [](const service::ServiceState& s) { return s.firmware.state == "Alarm"; }, 1.0));
  EXPECT_EQ(rig.state()->mode, Mode::kEstop);
  EXPECT_EQ(rig.state()->mission->status, MissionStatus::kFailed);
  // Latched: missions are refused, nothing moves, for as long as we wait.
  const auto refused = rig.svc().submit(to(scene.start));
  EXPECT_EQ(refused.kind, service::CommandResult::Kind::kConflict);
  const double t_e = rig.state()->t;
  ASSERT_TRUE(rig.wait_for([&](const service::ServiceState& s) { return s.t > t_e + 3; }, 5));
  EXPECT_EQ(rig.last_truth().firmware, mecanum_fw::State::kAlarm);
  EXPECT_LT(true_speed(rig.last_truth()), 1.0);
  EXPECT_EQ(rig.state()->mode, Mode::kEstop);
  ASSERT_TRUE(rig.svc().unlock().ok());
  const auto again = rig.svc().submit(to(scene.start));
  ASSERT_TRUE(again.ok()) << again.message;
  expect_reached(rig, rig.wait_mission(again.mission_id), "after unlock");
}

TEST(Service, BadMissionsAreRefusedAndChangeNothing) {
  const Scene scene = load_test_scene("demo-hall");
  ServiceRig rig(scene, 1);
  rig.start();
  const auto r = rig.svc().submit(to(scene.goal));
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(rig.wait_for([](const service::ServiceState& s) { return s.speed > 100; }, 30));
  using K = service::CommandResult::Kind;
  std::vector<std::pair<service::MissionRequest, std::string>> bad{
      {to({5000, 0, 0}), "goal"},                   // outside the workspace
      {to({-100, -500, 0}), "goal"},                // inside the wall
      {to({1000, -200, 0}), "goal"},                // inside pillar 2
      {to({0, 1200, NAN}), "goal"},                 // not finite
      {to({0, 1200, 0}, {{-1100, 300}}), "via[0]"}  // via inside pillar 1
  };
  // One deviation per via point, each finite and >= 0; one speed cap per leg.
  for (const auto& [devs, field] :
       std::vector<std::pair<std::vector<double>, std::string>>{{{10.0, 10.0}, "via_deviation"},
                                                                {{-1.0}, "via_deviation[0]"},
                                                                {{NAN}, "via_deviation[0]"}}) {
    service::MissionRequest m = to({0, 1200, 0}, {{-1600, 900}});
    m.via_deviation = devs;
    bad.push_back({m, field});
  }
  service::MissionRequest legs = to({0, 1200, 0}, {{-1600, 900}});
  legs.leg_speed = {100.0};
  bad.push_back({legs, "leg_speed"});
  for (const auto& [req, field] : bad) {
    const auto a = rig.svc().submit(req);
    EXPECT_EQ(a.kind, K::kInvalid) << field;
    EXPECT_EQ(a.field, field);
    EXPECT_EQ(rig.state()->mission->id, r.mission_id);
    EXPECT_EQ(rig.state()->mode, Mode::kMoving);
  }
  expect_reached(rig, rig.wait_mission(r.mission_id), "after bad requests");
  EXPECT_EQ(rig.state()->mission->replans, 0);
}

struct FaultCase {
  const char* name;
  std::vector<service::FaultCode> codes;  ///< the names this fault may rightly be given
  ServiceRig::Fault fault;
};

class ServiceFault : public ::testing::TestWithParam<FaultCase> {};

// Seeds x onset times (accelerating, cruising, in a blend): the fault ends in a
// named fault, the mission failed, the vehicle at rest, the firmware out of Run,
// and the service stays in fault.
TEST_P(ServiceFault, StopsTheVehicleWithANamedFault) {
  const FaultCase& c = GetParam();
  const Scene scene = load_test_scene("demo-hall");
  for (std::uint64_t seed : {1, 2, 3}) {
    for (double onset : {1.5, 4.0, 7.3}) {
      ServiceRig rig(scene, seed);
      rig.start();
      const auto r = rig.svc().submit(to(scene.goal));
      ASSERT_TRUE(r.ok());
      const double t0 = rig.state()->t;
      bool fired = false;
      rig.set_fault([&, t0](double t, sim::LockstepWorld& w) {
        if (!fired && t >= t0 + onset) {
          fired = true;
          c.fault(t, w);
        }
      });
      const std::string what = fmt::format("{} seed {} at {} s", c.name, seed, onset);
      ASSERT_TRUE(
          rig.wait_for([](const service::ServiceState& s) { return s.mode == Mode::kFault; }, 20))
          << what;
      const auto s = rig.state();
      ASSERT_FALSE(s->errors.empty()) << what;
      EXPECT_NE(std::find(c.codes.begin(), c.codes.end(), s->errors.front().code), c.codes.end())
          << what << ": " << service::fault_code_name(s->errors.front().code) << ": "
          << s->errors.front().message;
      EXPECT_EQ(s->mission->status, MissionStatus::kFailed) << what;
      const double tf = s->t;
      ASSERT_TRUE(rig.wait_for([&](const service::ServiceState& x) { return x.t > tf + 1.5; }, 3));
      EXPECT_LT(true_speed(rig.last_truth()), 1.0) << what;
      EXPECT_NE(rig.last_truth().firmware, mecanum_fw::State::kRun) << what;
      EXPECT_EQ(rig.state()->mode, Mode::kFault) << what << ": never restarts by itself";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Faults, ServiceFault,
    ::testing::Values(FaultCase{"radio_silent",
                                {service::FaultCode::kLinkSilent},
                                [](double, sim::LockstepWorld& w) {
                                  sim::LinkConfig l;
                                  l.loss = 1.0;
                                  w.set_link(l);
                                }},
                      FaultCase{"firmware_alarm",
                                {service::FaultCode::kFirmwareAlarm},
                                [](double, sim::LockstepWorld& w) { w.host_write("!"); }},
                      FaultCase{
                          "firmware_garbage",
                          {service::FaultCode::kLinkGarbage, service::FaultCode::kLinkRejected,
                           service::FaultCode::kLinkSilent, service::FaultCode::kFirmwareAlarm},
                          [](double, sim::LockstepWorld& w) {
                            sim::LinkConfig l;
                            l.corruption = 0.2;  // one byte in five has a bit flipped
                            w.set_downlink(l);
                          }},
                      FaultCase{"tracker_blind",
                                {service::FaultCode::kPoseLost},
                                [](double, sim::LockstepWorld& w) { w.set_tracker_blind(true); }},
                      FaultCase{"vehicle_blocked",
                                {service::FaultCode::kDeviation, service::FaultCode::kPoseLost},
                                [](double, sim::LockstepWorld& w) { w.block_vehicle(); }}),
    [](const ::testing::TestParamInfo<FaultCase>& i) { return std::string(i.param.name); });

// A tracker that turns slow mid-drive (every answer 150 ms late, 7 per second)
// is survived or ends in a named fault and a stop — never in a collision or an
// unnoticed drift. (At start-up such a tracker never gives five agreeing
// samples within 0.3 s: the service does not start; see test_engine.)
TEST(Service, SlowTrackerEndsSafely) {
  const Scene scene = load_test_scene("demo-hall");
  const auto outline = ConfigurationSpace::vehicle_outline(scene);
  for (std::uint64_t seed : {1, 2, 3}) {
    ServiceRig rig(scene, seed);
    rig.start();
    const auto r = rig.svc().submit(to(scene.goal));
    ASSERT_TRUE(r.ok());
    const double t0 = rig.state()->t;
    bool slowed = false;
    rig.set_fault([&, t0](double t, sim::LockstepWorld& w) {
      if (!slowed && t > t0 + 3.0) {
        slowed = true;
        w.set_tracker_timing(1.0 / 0.150, 0.150);
      }
    });
    const auto m = rig.wait_mission(r.mission_id);
    ASSERT_TRUE(m.ended()) << seed;
    if (m.status == MissionStatus::kReached) {
      expect_reached(rig, m, fmt::format("slow tracker seed {}", seed));
    } else {
      EXPECT_EQ(rig.state()->mode, Mode::kFault) << seed << ": " << m.end_reason;
      const double tf = rig.state()->t;
      ASSERT_TRUE(rig.wait_for([&](const service::ServiceState& x) { return x.t > tf + 1.5; }, 3));
      EXPECT_LT(true_speed(rig.last_truth()), 1.0) << seed;
    }
    for (const auto& s : rig.truth()) ASSERT_GT(outline.clearance(s.pose.position()), 0.0) << seed;
  }
}

// At rest without a mission, a tracker gap latches nothing: missions are
// refused while it lasts (and say why), and work again once the pose is back.
TEST(Service, TrackerGapAtRestRefusesMissionsUntilThePoseIsBack) {
  const Scene scene = load_test_scene("demo-hall");
  ServiceRig rig(scene, 4);
  rig.start();
  rig.set_fault([](double, sim::LockstepWorld& w) { w.set_tracker_blind(true); });
  ASSERT_TRUE(rig.wait_for([](const service::ServiceState& s) { return !s.tracker.ok; }, 2));
  const double t0 = rig.state()->t;
  ASSERT_TRUE(rig.wait_for([&](const service::ServiceState& s) { return s.t > t0 + 1; }, 3));
  EXPECT_EQ(rig.state()->mode, Mode::kIdle);
  const auto refused = rig.svc().submit(to(scene.goal));
  EXPECT_EQ(refused.kind, service::CommandResult::Kind::kUnavailable);
  EXPECT_NE(refused.message.find("tracker"), std::string::npos) << refused.message;
  rig.set_fault([](double, sim::LockstepWorld& w) { w.set_tracker_blind(false); });
  ASSERT_TRUE(rig.wait_for([](const service::ServiceState& s) { return s.tracker.ok; }, 2));
  const auto r = rig.svc().submit(to(scene.goal));
  ASSERT_TRUE(r.ok()) << r.message;
  expect_reached(rig, rig.wait_mission(r.mission_id), "after the tracker gap");
}

// metrics.json's dynamic clearances: all the time, and only while the true vehicle moves
// (issue 11's judged outcome): a person who walks into the vehicle after it stopped
// touches it, but not while it moves. From the scene's own motion, computed here by hand.
TEST(SessionReport, TheJudgedDynamicClearanceCountsOnlyWhileTheVehicleMoves) {
  Scene scene;
  scene.vehicle_radius = 200;
  DynamicObstacle person;
  person.shape = CircleObstacle{{1000, 0}, 100};
  person.path = {{1000, 0, 0}, {-400, 0, 7}};  // 200 mm/s towards the vehicle
  scene.dynamic_obstacles.push_back(person);
  std::vector<service::SessionSample> log;
  for (int i = 0; i <= 1000; ++i) {
    service::SessionSample s;
    s.tick.t = 0.01 * i;
    // 200 mm/s from x = -1000 until t = 3 s (x = -400), then at rest there.
    s.truth = Pose2{std::min(-400.0, -1000.0 + 200.0 * s.tick.t), 0, 0};
    log.push_back(s);
  }
  const service::SessionMetrics m = service::evaluate_session(scene, log, {});
  // At rest from x = -400: the person walks over it (its centre inside the person's
  // circle, whose distance is 0 inside: -200, the vehicle's radius).
  EXPECT_NEAR(m.dynamic_min_clearance_mm, -200.0, 1e-6);
  // Moving until t = 3 s: the person at x = 1000 - 1400 * 3 / 7 = 400, 800 mm between the
  // centres, 800 - 100 - 200 = 500 mm between the outlines.
  EXPECT_NEAR(m.dynamic_min_clearance_moving_mm, 500.0, 1e-6);
  // Without dynamic obstacles: none (null in metrics.json).
  scene.dynamic_obstacles.clear();
  EXPECT_TRUE(
      std::isnan(service::evaluate_session(scene, log, {}).dynamic_min_clearance_moving_mm));
}
