// Moving obstacles and other vehicles in the simulated world: collisions
// (the vehicle stops dead, the collision names what it touched) and sonar
// echoes, asserted on the true vehicle pose and the scene's own motion.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <thread>

#include "core/units.hpp"
#include "sim/lockstep_world.hpp"
#include "world_fixtures.hpp"

using namespace mecanum;
using namespace mecanum::sim;
using mecanum::testing::open_hall;

namespace {

DynamicObstacle moving_circle(double r, std::vector<std::array<double, 3>> path) {
  DynamicObstacle d;
  d.shape = CircleObstacle{{path.front()[0], path.front()[1]}, r};
  d.path = std::move(path);
  return d;
}

/// Distance from the true vehicle disc to dynamic obstacle i at the world's time (< 0: overlap).
double gap(const LockstepWorld& w, std::size_t i) {
  const auto o = w.scene().dynamic_obstacles[i].at(w.now());
  return o ? obstacle_distance(*o, w.vehicle().pose().position()) - w.scene().vehicle_radius
           : INFINITY;
}

/// Drives with `line` for `seconds` in 1 ms steps (the host resends every 100 ms), recording the
/// smallest gap to dynamic obstacle 0 while the vehicle moves.
double drive(LockstepWorld& w, const std::string& line, double seconds) {
  double least = INFINITY;
  for (int k = 0; k < static_cast<int>(std::lround(seconds * 1000)); ++k) {
    if (k % 100 == 0) w.host_write(line);
    w.advance(0.001);
    if (!w.scene().dynamic_obstacles.empty()) least = std::min(least, gap(w, 0));
  }
  return least;
}

}  // namespace

TEST(SimDynamic, VehicleDrivenIntoAMovingCircleStopsWithANamedCollision) {
  Scene s = open_hall();
  // A person (r 150) walking along +x at 50 mm/s ahead of the vehicle, which follows at 200.
  s.dynamic_obstacles = {moving_circle(150, {{900, 0, 0}, {1900, 0, 20}})};
  s.dynamic_obstacles[0].name = "person";
  LockstepWorld w(s, WorldConfig::ideal_world());
  const double least = drive(w, "V 200 0 0\n", 8.0);
  ASSERT_TRUE(w.vehicle().collided());
  EXPECT_NE(w.vehicle().collision().find("dynamic obstacle 0 'person' (circle)"), std::string::npos)
      << w.vehicle().collision();
  // It stopped where it touched: never more than one physics step (0.2 mm) into the disc...
  EXPECT_GT(least, -0.5);
  // ... and it stays dead while the person walks on.
  const Pose2 at_stop = w.vehicle().pose();
  drive(w, "V 200 0 0\n", 1.0);
  EXPECT_EQ(w.vehicle().pose(), at_stop);
  // The gap closed at 150 mm/s from 900 - 150 - 275 = 475 mm: about 3.2 s plus the ramp.
  EXPECT_GT(w.now(), 3.0);
}

TEST(SimDynamic, AMovingObstacleThatRunsIntoAVehicleAtRestDoesNotStopIt) {
  Scene s = open_hall();
  // Crosses the standing vehicle's position from the side, 0.5 m/s.
  s.dynamic_obstacles = {moving_circle(150, {{0, -1500, 0}, {0, 1500, 6}})};
  LockstepWorld w(s, WorldConfig::ideal_world());
  w.advance(6.0);
  EXPECT_FALSE(w.vehicle().collided()) << w.vehicle().collision();
  EXPECT_GT(w.vehicle().contact_steps_at_rest(), 0u);  // it did pass over the vehicle
  drive(w, "V 200 0 0\n", 2.0);                        // and the vehicle can still drive
  EXPECT_GT(w.vehicle().pose().x, 250.0);
  EXPECT_FALSE(w.vehicle().collided());
}

TEST(SimDynamic, BoxAppearingAtFiveSecondsStopsTheVehicleOnlyAfterFiveSeconds) {
  Scene s = open_hall();
  DynamicObstacle box;
  box.shape = PolygonObstacle{{{1000, -300}, {1200, -300}, {1200, 300}, {1000, 300}}};
  box.appear = 5.0;
  box.vanish = 20.0;
  s.dynamic_obstacles = {box};
  {  // Driving through the box's place before it appears: no collision.
    LockstepWorld w(s, WorldConfig::ideal_world());
    drive(w, "V 400 0 0\n", 4.5);
    EXPECT_GT(w.vehicle().pose().x, 1500.0);
    EXPECT_FALSE(w.vehicle().collided()) << w.vehicle().collision();
  }
  {  // After it appeared: stopped at its face, the collision names the polygon.
    LockstepWorld w(s, WorldConfig::ideal_world());
    w.advance(5.0);
    EXPECT_FALSE(w.vehicle().collided());
    const double least = drive(w, "V 300 0 0\n", 5.0);
    ASSERT_TRUE(w.vehicle().collided());
    EXPECT_NE(w.vehicle().collision().find("dynamic obstacle 0 (polygon)"), std::string::npos)
        << w.vehicle().collision();
    EXPECT_NEAR(w.vehicle().pose().x, 1000 - 275, 0.5);
    EXPECT_GT(least, -0.5);
  }
}

TEST(SimDynamic, SonarInTheWorldSeesTheBoxOnlyAfterItAppears) {
  Scene s = open_hall();
  DynamicObstacle box;
  box.shape = PolygonObstacle{{{700, -300}, {900, -300}, {900, 300}, {700, 300}}};
  box.appear = 5.0;
  s.dynamic_obstacles = {box};
  LockstepWorld w(s, WorldConfig::ideal_world());
  w.advance(4.9);
  EXPECT_FALSE(w.sonar_echo(0x12, w.now()));
  w.advance(0.1);
  EXPECT_NEAR(*w.sonar_echo(0x12, w.now()), 500.0, 1e-6);  // 700 - 200 (the sensor's mount)
  EXPECT_FALSE(w.sonar_echo(0x14, w.now()));
}

TEST(SimDynamic, SonarNoiseIsOnByDefaultAndOffWhenIdeal) {
  Scene s = open_hall();
  s.obstacles = {PolygonObstacle{{{700, -300}, {900, -300}, {900, 300}, {700, 300}}}};
  WorldConfig noisy;
  noisy.seed = 4;
  LockstepWorld w(s, noisy);
  int differ = 0, missed = 0;
  for (int k = 0; k < 1000; ++k) {
    const auto r = w.sonar_echo(0x12, 0.0);
    if (!r) {
      ++missed;
      continue;
    }
    EXPECT_NEAR(*r, 500.0, 5 * 10.0);  // 5 sigma of 1 % + 5 mm
    differ += std::abs(*r - 500.0) > 1e-6;
  }
  EXPECT_GT(differ, 900);
  EXPECT_GT(missed, 5);
  EXPECT_LT(missed, 45);
}

TEST(SimFleet, TwoVehiclesDrivenTowardsEachOtherEchoAndCollide) {
  const Scene s = open_hall();
  auto hall = std::make_shared<SharedHall>(std::vector<std::string>{"sim-001", "sim-002"}, 275.0);
  Scene sa = s, sb = s;
  sa.start = {-750, 0, 0};
  sb.start = {750, 0, kPi};
  WorldConfig ca = WorldConfig::ideal_world(1), cb = WorldConfig::ideal_world(2);
  ca.hall = cb.hall = hall;
  ca.hall_slot = 0, cb.hall_slot = 1;
  LockstepWorld a(sa, ca), b(sb, cb);
  // Both published on construction; a refreshes its view after b joined.
  a.advance(0.01);
  b.advance(0.01);
  // Front sensors: 1500 between the centres - 275 (the other's radius) - 200 (mount) = 1025.
  EXPECT_NEAR(*a.sonar_echo(0x12, a.now()), 1025.0, 1e-6);
  EXPECT_NEAR(*b.sonar_echo(0x12, b.now()), 1025.0, 1e-6);
  EXPECT_FALSE(a.sonar_echo(0x14, a.now()));
  // Drive both forward at 200 mm/s, stepping the two worlds in turns of 10 ms as two threads
  // would; record the least distance between the true centres.
  double least = INFINITY;
  for (int k = 0; k < 600; ++k) {
    if (k % 10 == 0) a.host_write("V 200 0 0\n"), b.host_write("V 200 0 0\n");
    a.advance(0.01);
    b.advance(0.01);
    least = std::min(least, (a.vehicle().pose().position() - b.vehicle().pose().position()).norm());
  }
  ASSERT_TRUE(a.vehicle().collided());
  ASSERT_TRUE(b.vehicle().collided());
  EXPECT_NE(a.vehicle().collision().find("touches vehicle sim-002"), std::string::npos)
      << a.vehicle().collision();
  EXPECT_NE(b.vehicle().collision().find("touches vehicle sim-001"), std::string::npos)
      << b.vehicle().collision();
  // Each sees the other as it was up to 10 ms ago: at 200 mm/s each, at most 2 + 2 mm late.
  EXPECT_GT(least, 2 * 275.0 - 4.5);
  EXPECT_LT(least, 2 * 275.0 + 0.5);
  // Nose to nose: the front sensors now hear the other at about 550 - 275 - 200 = 75 mm.
  EXPECT_NEAR(*a.sonar_echo(0x12, a.now()), 75.0, 5.0);
}

TEST(SimFleet, HallSnapshotsAreConsistentUnderConcurrentWorlds) {
  // Two worlds advanced by two threads at once (as fleet-sim does): each sees the other
  // where it stands; no data race (the ASan/TSan builds run this too).
  const Scene s = open_hall();
  auto hall = std::make_shared<SharedHall>(std::vector<std::string>{"a", "b"}, 275.0);
  Scene sa = s, sb = s;
  sa.start = {-1000, 0, 0};
  sb.start = {1000, 0, 0};
  WorldConfig ca = WorldConfig::ideal_world(1), cb = WorldConfig::ideal_world(2);
  ca.hall = cb.hall = hall;
  cb.hall_slot = 1;
  LockstepWorld a(sa, ca), b(sb, cb);
  std::thread tb([&] { b.advance(2.0); });
  a.advance(2.0);
  tb.join();
  a.advance(0.01);
  ASSERT_EQ(a.other_vehicles().size(), 1u);
  EXPECT_EQ(a.other_vehicles()[0].centre, (Vec2{1000, 0}));
  EXPECT_EQ(a.other_vehicles()[0].slot, 1u);
  EXPECT_NEAR(*a.sonar_echo(0x12, a.now()), 2000 - 275 - 200, 1e-6);
}

TEST(SimDynamic, ASonarPastItsFailAtAndAMissingOneDoNotAnswer) {
  Scene s = open_hall();
  s.obstacles = {PolygonObstacle{{{700, -300}, {900, -300}, {900, 300}, {700, 300}}}};
  s.sonars = default_sonars();
  s.sonars[1].fail_at = 3.0;  // 0x12, the front sensor
  s.sonars.pop_back();        // no 0x14
  LockstepWorld w(s, WorldConfig::ideal_world());
  EXPECT_NEAR(*w.sonar_echo(0x12, 2.999), 500.0, 1e-6);
  EXPECT_TRUE(std::isnan(*w.sonar_echo(0x12, 3.0)));  // dead from fail_at on
  EXPECT_TRUE(std::isnan(*w.sonar_echo(0x12, 100.0)));
  EXPECT_TRUE(std::isnan(*w.sonar_echo(0x14, 0.0)));  // not mounted
  EXPECT_FALSE(w.sonar_echo(0x13, 0.0));              // mounted, alive, nothing in range
}

TEST(SimDynamic, ShippedDynamicScenesBlockTheStraightPath) {
  // Each scene of scenes/dynamic is a real threat: a vehicle that drives straight at 200 mm/s
  // and does not look (no host, no sonars) runs into its dynamic obstacle.
  struct Case {
    const char* file;
    const char* hits;
  };
  for (const Case c :
       {Case{"crossing", "'person' (circle)"}, Case{"box", "'box' (polygon)"},
        Case{"head-on", "'trolley' (circle)"}, Case{"corridor-blocked", "'box' (polygon)"},
        Case{"never-opens", "'box' (polygon)"}, Case{"sonar-dies", "'box'"}}) {
    const auto scene =
        load_scene(std::string(MECANUM_SOURCE_DIR) + "/scenes/dynamic/" + c.file + ".yaml");
    ASSERT_TRUE(scene) << scene.error();
    LockstepWorld w(*scene, WorldConfig::ideal_world());
    drive(w, "V 200 0 0\n", 25.0);
    ASSERT_TRUE(w.vehicle().collided()) << c.file;
    EXPECT_NE(w.vehicle().collision().find(c.hits), std::string::npos)
        << c.file << ": " << w.vehicle().collision();
  }
}
