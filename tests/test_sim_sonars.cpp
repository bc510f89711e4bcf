// The scene's sonars end to end in the simulated lab: the sonar geometry
// model answers the firmware's own bus driver (sim/sonar_bus_model), and the
// host reads the ranges from the status report over the radio link, as the
// service does. Asserted on what the scene puts where.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "io/vehicle_reply.hpp"
#include "sim/lockstep_world.hpp"

using namespace mecanum;
using namespace mecanum::sim;
using Kind = io::SonarReading::Kind;

namespace {

Scene hall_with_box_ahead() {
  Scene s;
  s.workspace = {-3000, 3000, -3000, 3000};
  s.vehicle_radius = 275;
  s.start = {0, 0, 0};
  s.goal = {1000, 0, 0};
  // 500 mm ahead of the front sensor (mounted at x = 200).
  s.obstacles = {PolygonObstacle{{{700, -300}, {900, -300}, {900, 300}, {700, 300}}}};
  return s;
}

struct Report {
  double t;
  io::StatusReport status;
};

/// Runs the world for `seconds`, asking for a status report every 50 ms; the parsed reports.
std::vector<Report> run(LockstepWorld& w, double seconds) {
  std::vector<Report> out;
  std::string pending;
  for (int k = 0; k < static_cast<int>(std::lround(seconds / 0.05)); ++k) {
    w.host_write("?");
    w.advance(0.05);
    pending += w.host_read();
    for (std::size_t nl; (nl = pending.find('\n')) != std::string::npos;) {
      std::string line = pending.substr(0, nl);
      pending.erase(0, nl + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      const io::Reply r = io::parse_reply(line);
      if (r.kind == io::ReplyKind::kStatus) out.push_back({w.now(), r.status});
    }
  }
  return out;
}

}  // namespace

TEST(SimSonars, ABoxAheadReachesTheHostAt500mm) {
  LockstepWorld w(hall_with_box_ahead(), WorldConfig::ideal_world());
  const auto reports = run(w, 2.0);
  ASSERT_GT(reports.size(), 30u);
  const auto& last = reports.back().status;
  ASSERT_TRUE(last.has_sonar);
  EXPECT_EQ(last.sonar[1].kind, Kind::kRange);                                // 0x12, front
  EXPECT_DOUBLE_EQ(last.sonar[1].range_mm, 500.0);                            // whole cm on the bus
  for (int i : {0, 2, 3}) EXPECT_EQ(last.sonar[i].kind, Kind::kNoEcho) << i;  // open hall
}

TEST(SimSonars, WithDefaultNoiseTheRangeScattersAroundTheTruth) {
  WorldConfig cfg;
  cfg.seed = 9;
  LockstepWorld w(hall_with_box_ahead(), cfg);
  const auto reports = run(w, 10.0);
  int n = 0, near = 0;
  double sum = 0;
  for (const auto& r : reports) {
    if (r.t < 0.5 || r.status.sonar[1].kind != Kind::kRange) continue;
    ++n;
    sum += r.status.sonar[1].range_mm;
    near += std::abs(r.status.sonar[1].range_mm - 500.0) <= 30.0;  // 3 sigma of 1 % + 5 mm
  }
  ASSERT_GT(n, 150);
  EXPECT_NEAR(sum / n, 500.0, 5.0);
  EXPECT_GT(near, 0.97 * n);
}

TEST(SimSonars, ABoxPutDownAtFiveSecondsIsReportedOnlyAfterwards) {
  Scene s = hall_with_box_ahead();
  DynamicObstacle box;
  box.shape = s.obstacles.front();
  box.appear = 5.0;
  s.obstacles.clear();
  s.dynamic_obstacles = {box};
  LockstepWorld w(s, WorldConfig::ideal_world());
  bool seen_after = false;
  for (const auto& r : run(w, 7.0)) {
    const auto& front = r.status.sonar[1];
    // A reading is taken at its ping, `age` before the report.
    const double taken = r.t - front.age_s;
    if (front.kind == Kind::kRange) {
      EXPECT_GE(taken, 5.0 - 0.011) << "a range taken at " << taken << " s";
      EXPECT_DOUBLE_EQ(front.range_mm, 500.0);
      seen_after = true;
    } else if (r.t > 0.5) {
      EXPECT_EQ(front.kind, Kind::kNoEcho) << r.t;
      EXPECT_LT(taken, 5.0 + 0.011) << r.t;
    }
  }
  EXPECT_TRUE(seen_after);
}

TEST(SimSonars, ASensorDiesAtFailAtAndTheOthersGoOn) {
  Scene s = hall_with_box_ahead();
  s.obstacles.push_back(
      PolygonObstacle{{{-900, -300}, {-600, -300}, {-600, 300}, {-900, 300}}});  // 400 behind
  s.sonars[1].fail_at = 3.0;                                                     // front
  LockstepWorld w(s, WorldConfig::ideal_world());
  double dead_at = -1;
  for (const auto& r : run(w, 6.0)) {
    if (r.t < 0.5) continue;
    const auto& front = r.status.sonar[1];
    if (r.t < 3.0) {
      EXPECT_EQ(front.kind, Kind::kRange) << r.t;
    }
    if (front.kind == Kind::kDead && dead_at < 0) dead_at = r.t;
    if (dead_at >= 0) {
      EXPECT_EQ(front.kind, Kind::kDead) << r.t;  // for good
    }
    EXPECT_EQ(r.status.sonar[3].kind, Kind::kRange) << r.t;  // the back one goes on
    EXPECT_DOUBLE_EQ(r.status.sonar[3].range_mm, 400.0);
  }
  ASSERT_GT(dead_at, 3.0);
  EXPECT_LT(dead_at, 3.0 + 1.0);  // the firmware gives up on it within three rounds
}

TEST(SimSonars, NoSonarsInTheSceneMeansNoSensorAnswers) {
  Scene s = hall_with_box_ahead();
  s.sonars = {};
  LockstepWorld w(s, WorldConfig::ideal_world());
  const auto reports = run(w, 2.0);
  ASSERT_FALSE(reports.empty());
  for (int i = 0; i < 4; ++i) EXPECT_EQ(reports.back().status.sonar[i].kind, Kind::kDead) << i;
}

TEST(SimSonars, AnotherVehicleAheadEchoesThroughTheBus) {
  auto hall = std::make_shared<SharedHall>(std::vector<std::string>{"a", "b"}, 275.0);
  Scene sa = hall_with_box_ahead(), sb = sa;
  sa.obstacles.clear(), sb.obstacles.clear();
  sb.start = {1500, 0, 0};  // 1500 - 275 - 200 = 1025 mm from a's front sensor
  WorldConfig ca = WorldConfig::ideal_world(1), cb = WorldConfig::ideal_world(2);
  ca.hall = cb.hall = hall;
  cb.hall_slot = 1;
  LockstepWorld a(sa, ca), b(sb, cb);
  b.advance(0.01);
  const auto reports = run(a, 1.5);
  ASSERT_FALSE(reports.empty());
  EXPECT_EQ(reports.back().status.sonar[1].kind, Kind::kRange);
  EXPECT_DOUBLE_EQ(reports.back().status.sonar[1].range_mm,
                   1030.0);  // 1025 in whole cm (102.5 -> 103)
  EXPECT_EQ(reports.back().status.sonar[3].kind, Kind::kNoEcho);
}
