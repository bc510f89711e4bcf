// Processor in the loop: the real firmware ELF in simavr as the simulated
// vehicle (src/sim/avr_firmware.hpp). Judged on physics: the true body motion
// against the commanded twist, the true pose against the firmware's own
// odometry and against the host-compiled core driven by the same bytes, and a
// whole scene driven by the vehicle service to the goal.
//
// Release build only: the firmware ELF is not built under the sanitizers
// (avr-g++ is not instrumented), and libsimavr is not instrumented either, so
// an ASan run would check nothing of the AVR runner's own code that the
// release run does not.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iterator>
#include <limits>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "core/angle.hpp"
#include "io/vehicle_reply.hpp"
#include "service_rig.hpp"
#include "sim/avr_firmware.hpp"
#include "sim/lockstep_world.hpp"
#include "world_fixtures.hpp"

using namespace mecanum;
using namespace mecanum::sim;
using mecanum::testing::drive;
using mecanum::testing::open_hall;

namespace {

const std::string kElf = MECANUM_FIRMWARE_ELF;

WorldConfig pil_world(bool avr) {
  WorldConfig w = WorldConfig::ideal_world();
  if (avr) w.vehicle.firmware_elf = kElf;
  return w;
}

/// The newest status report in `text`.
std::optional<io::StatusReport> last_status(const std::string& text) {
  std::optional<io::StatusReport> out;
  std::size_t from = 0;
  while (from < text.size()) {
    std::size_t end = text.find('\n', from);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(from, end - from);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty()) {
      const io::Reply r = io::parse_reply(line);
      if (r.kind == io::ReplyKind::kStatus) out = r.status;
    }
    from = end + 1;
  }
  return out;
}

}  // namespace

TEST(PilElf, RefusesWhatIsNotAnAvrFirmware) {
  EXPECT_TRUE(check_avr_elf(kElf)) << check_avr_elf(kElf).error();
  const std::string dir = ::testing::TempDir();
  const std::string text = dir + "/pil-not-elf.txt";
  std::ofstream(text) << "not an ELF file at all\n";
  EXPECT_NE(check_avr_elf("/nonexistent/mecanum-fw.elf").error().find("no such file"),
            std::string::npos);
  EXPECT_NE(check_avr_elf(dir).error().find("not a regular file"), std::string::npos);
  EXPECT_NE(check_avr_elf(text).error().find("not an ELF file"), std::string::npos);
  // The test binary itself: an ELF, but 64-bit for the host's machine.
  const auto host = check_avr_elf("/proc/self/exe");
  ASSERT_FALSE(host);
  EXPECT_NE(host.error().find("not a 32-bit"), std::string::npos) << host.error();
  // An AVR ELF header with the machine field changed (EM_ARM = 40).
  {
    std::ifstream in(kElf, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    bytes[18] = 40;
    bytes[19] = 0;
    std::ofstream(dir + "/pil-arm.elf", std::ios::binary) << bytes;
    const auto arm = check_avr_elf(dir + "/pil-arm.elf");
    ASSERT_FALSE(arm);
    EXPECT_NE(arm.error().find("not AVR"), std::string::npos) << arm.error();
  }
  // A world with a bad firmware fails with the reason, not a crash.
  WorldConfig w = pil_world(false);
  w.vehicle.firmware_elf = text;
  try {
    LockstepWorld world(open_hall(), w);
    ADD_FAILURE() << "a text file was accepted as firmware";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not an ELF file"), std::string::npos) << e.what();
  }
}

// The same bytes to the host core and to the AVR binary, in an ideal world
// (no slip, no latency): the real binary must move the vehicle as the
// kinematics say, and as the host-compiled core does.
TEST(Pil, AvrBinaryDrivesLikeTheHostCoreAndItsOdometryIsTrue) {
  LockstepWorld host(open_hall(), pil_world(false)), avr(open_hall(), pil_world(true));
  EXPECT_EQ(avr.vehicle().firmware_description().find("AVR"), 0u);
  const auto wall0 = std::chrono::steady_clock::now();
  const std::clock_t cpu0 = std::clock();
  struct Leg {
    std::string line;
    Twist2 twist;
    double seconds;
  };
  const Leg legs[] = {{"V 150 50 0.3\n", {150, 50, 0.3}, 2.0},
                      {"V -100 80 -0.2\n", {-100, 80, -0.2}, 1.5},
                      {"V 0 -200 0\n", {0, -200, 0}, 1.5}};
  for (const Leg& leg : legs) {
    for (LockstepWorld* w : {&host, &avr}) {
      drive(*w, leg.line, leg.seconds);
      // Cruising at the end of the leg: the true body twist is the commanded
      // one (ramps are over; the wheel loop holds the speed within a count per tick).
      const Twist2& t = w->vehicle().body_twist();
      const char* who = w == &avr ? "avr" : "host";
      EXPECT_NEAR(t.vx, leg.twist.vx, 3.0) << who << " " << leg.line;
      EXPECT_NEAR(t.vy, leg.twist.vy, 3.0) << who << " " << leg.line;
      EXPECT_NEAR(t.omega, leg.twist.omega, 0.01) << who << " " << leg.line;
    }
  }
  for (LockstepWorld* w : {&host, &avr}) {
    w->host_write("S\n");
    w->advance(1.0);
    w->host_read();
    w->host_write("?");
    w->advance(0.1);
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const double cpu = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  RecordProperty("avr_sim_seconds", fmt::format("{:.1f}", avr.now()));
  RecordProperty("wall_seconds_both", fmt::format("{:.2f}", wall));
  // How fast simavr runs the binary here (the host core's share is negligible).
  std::printf("AVR binary: %.1f s simulated in %.2f s of CPU (%.1fx real time), %.2f s wall\n",
              avr.now(), cpu, avr.now() / cpu, wall);
  const Pose2 ph = host.vehicle().pose(), pa = avr.vehicle().pose();
  EXPECT_GT(std::hypot(pa.x, pa.y), 100.0);  // it did drive (the legs partly cancel)
  // The two firmwares differ only in when they see the bytes (the AVR's UART
  // takes 0.19 ms a character, its main loop a line per pass) and in when the
  // tick falls within the 1 ms physics step: a few ms of 200 mm/s.
  EXPECT_NEAR(pa.x, ph.x, 3.0);
  EXPECT_NEAR(pa.y, ph.y, 3.0);
  EXPECT_NEAR(angle_diff(pa.phi, ph.phi), 0.0, 0.005);
  // At rest, the binary's own odometry (its status report) is the true pose:
  // ideal wheels, so only the encoder quantisation (0.1 mm) and the fixed point.
  const auto st = last_status(avr.host_read());
  ASSERT_TRUE(st) << "no status report from the AVR";
  EXPECT_EQ(st->state, io::FirmwareState::kIdle);
  EXPECT_NEAR(st->odometry.x, pa.x, 1.0);
  EXPECT_NEAR(st->odometry.y, pa.y, 1.0);
  EXPECT_NEAR(angle_diff(st->odometry.phi, pa.phi), 0.0, 0.003);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(st->wheel_speed[i], 0.0);
  EXPECT_NEAR(avr.vehicle().body_twist().vx, 0.0, 1e-6);
}

// The scene's goal as one mission on the real binary through the vehicle service (the same
// code as `mecanum serve --sim --firmware ELF`), in the default noisy world; the rig stays
// for the test's own checks of the truth.
struct BinaryRun {
  mecanum::testing::ServiceRig rig;
  service::MissionInfo mission;
  explicit BinaryRun(const Scene& scene)
      : rig(scene, 1, false, 1e9, {}, [](WorldConfig& w) { w.vehicle.firmware_elf = kElf; }) {
    rig.start();
    const auto r = rig.svc().submit({scene.goal, {}});
    EXPECT_TRUE(r.ok()) << r.message;
    if (r.ok()) mission = rig.wait_mission(r.mission_id);
    rig.svc().shutdown();
  }
};

// A whole scene on the real binary through the vehicle service: the goal
// metrics of the host-compiled core.
TEST(Pil, ServiceDrivesASceneToTheGoalOnTheRealBinary) {
  using namespace mecanum::testing;
  // With the scene's sonars: the binary's driver talks to them over its pin-level bus.
  const Scene scene = load_test_scene("thesis-lab");
  const auto outline = ConfigurationSpace::vehicle_outline(scene);
  const auto wall0 = std::chrono::steady_clock::now();
  BinaryRun run(scene);
  mecanum::testing::ServiceRig& rig = run.rig;
  const auto& m = run.mission;
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  ASSERT_EQ(m.status, service::MissionStatus::kReached) << m.end_reason;
  const TruthSample end = rig.last_truth();
  EXPECT_LE((end.pose.position() - scene.goal.position()).norm(), 5.0);
  EXPECT_LE(std::abs(angle_diff(end.pose.phi, scene.goal.phi)), 0.01);
  EXPECT_FALSE(end.firmware);  // the state is the AVR's own, not visible here
  for (const auto& s : rig.truth()) ASSERT_GT(outline.clearance(s.pose.position()), 0.0);
  // Tracking, judged on the truth: the true pose against the reference the
  // service commanded, every tick while the mission moved the vehicle.
  double sum = 0;
  long n = 0;
  for (const auto& s : rig.svc().log()) {
    if (!s.truth || s.tick.mode != service::Mode::kMoving || s.tick.mission != m.id) continue;
    sum += (s.truth->position() - s.tick.reference.position()).norm_sq();
    ++n;
  }
  ASSERT_GT(n, 100);
  const double rms = std::sqrt(sum / static_cast<double>(n));
  EXPECT_LE(rms, 10.0);
  RecordProperty("simulated_s", fmt::format("{:.1f}", m.ended_t));
  RecordProperty("wall_s", fmt::format("{:.1f}", wall));
  RecordProperty("true_rms_mm", fmt::format("{:.2f}", rms));
  std::printf("thesis-lab on the AVR binary: %.1f s simulated in %.1f s wall, true RMS %.2f mm\n",
              m.ended_t, wall, rms);
}

// The binary's own sonar driver (software UART on D6, transceiver direction on D13) against
// the scene's sensors on the pin-level bus: what the scene puts where reaches the host.
TEST(PilSonar, TheBinaryReportsTheSceneOverItsPinLevelBus) {
  Scene scene = open_hall();
  // 500 mm ahead of the front sensor (0x12, mounted at x = 200); nothing else within range.
  scene.obstacles = {PolygonObstacle{{{700, -300}, {900, -300}, {900, 300}, {700, 300}}}};
  LockstepWorld w(scene, pil_world(true));
  std::string replies;
  for (int k = 0; k < 20; ++k) {
    w.host_write("?");
    w.advance(0.1);
    replies += w.host_read();
  }
  const auto st = last_status(replies);
  ASSERT_TRUE(st) << replies;
  ASSERT_TRUE(st->has_sonar) << replies;
  EXPECT_EQ(st->sonar[1].kind, io::SonarReading::Kind::kRange);
  EXPECT_DOUBLE_EQ(st->sonar[1].range_mm, 500.0);  // whole cm on the bus
  for (int i : {0, 2, 3})
    EXPECT_EQ(st->sonar[i].kind, io::SonarReading::Kind::kNoEcho) << i << ": " << replies;
  // A sensor that dies is reported dead by the binary (it stops answering on the wire).
  scene.sonars[3].fail_at = 1.0;
  LockstepWorld dying(scene, pil_world(true));
  replies.clear();
  for (int k = 0; k < 40; ++k) {
    dying.host_write("?");
    dying.advance(0.1);
    replies += dying.host_read();
  }
  const auto late = last_status(replies);
  ASSERT_TRUE(late && late->has_sonar) << replies;
  EXPECT_EQ(late->sonar[3].kind, io::SonarReading::Kind::kDead) << replies;
  EXPECT_EQ(late->sonar[1].kind, io::SonarReading::Kind::kRange);
}

// A wall put down across the hall while the vehicle drives towards it, seen only by the
// sonars the real binary reads (the planner does not know it): the service on the binary
// stops the vehicle short of it, waits at rest, and reaches the goal once it is gone.
TEST(PilSonar, AWallPutDownAcrossThePathStopsTheVehicleOnTheRealBinary) {
  using namespace mecanum::testing;
  auto loaded = load_scene(std::string(MECANUM_SOURCE_DIR) + "/tests/scenes/obstacle-open.yaml");
  ASSERT_TRUE(loaded) << loaded.error();
  Scene scene = *loaded;
  DynamicObstacle wall;
  wall.shape = PolygonObstacle{{{300, -1500}, {500, -1500}, {500, 1200}, {300, 1200}}};
  wall.appear = 4.0;
  wall.vanish = 22.0;
  scene.dynamic_obstacles.push_back(wall);
  BinaryRun run(scene);
  mecanum::testing::ServiceRig& rig = run.rig;
  const auto& m = run.mission;
  ASSERT_EQ(m.status, service::MissionStatus::kReached) << m.end_reason;
  const TruthSample end = rig.last_truth();
  EXPECT_LE((end.pose.position() - scene.goal.position()).norm(), 5.0);
  // The truth: the disc never touches the wall or the shelf, and it passed the wall's line
  // only after the wall was gone. Meanwhile the engine replanned around the parts of the
  // wall the binary's ranges showed (looking along it for an end; it may also come to rest).
  // Without a working bus the binary reports its sensors dead and the service never starts
  // (fail safe); with a bus that misread the ranges the vehicle would run into the wall the
  // planner does not know.
  double clearance = 1e300, at_rest_s = 0, last_t = -1;
  for (const auto& s : rig.truth()) {
    double d = dynamic_obstacle_distance(scene.dynamic_obstacles, s.pose.position(), s.t);
    for (const Obstacle& o : scene.obstacles)
      d = std::min(d, obstacle_distance(o, s.pose.position()));
    clearance = std::min(clearance, d - scene.vehicle_radius);
    const bool at_rest = std::hypot(s.twist.vx, s.twist.vy) < 5.0 && std::abs(s.twist.omega) < 0.01;
    if (at_rest && last_t >= 0 && s.t > wall.appear && s.t < wall.vanish) at_rest_s += s.t - last_t;
    last_t = s.t;
    if (s.t < wall.vanish) {
      EXPECT_LT(s.pose.x, 300.0 - scene.vehicle_radius) << "t " << s.t;
    }
  }
  std::printf(
      "wall across the path on the AVR binary: clearance %.0f mm, at rest %.1f s, %d replans\n",
      clearance, at_rest_s, m.replans);
  EXPECT_GT(clearance, 0.0);
  EXPECT_GE(m.replans, 1);
}

// The seam for more hardware on the AVR's pins (the sonar bus later): a device
// hears the firmware's output pins change and acts at the times it asks for.
TEST(PilPins, DeviceHearsOutputPinsAndActsOnTime) {
  // Watches motor 3's DIR pin (D8 = PB0, channel 2): that side is mirrored, so driving
  // forward sets it low.
  struct DirProbe final : AvrPinDevice {
    std::vector<std::pair<double, bool>> changes;
    double wake = 0.25, woke = -1;
    [[nodiscard]] std::vector<AvrPin> watched() const override { return {{'B', 0}}; }
    void on_pin(AvrPin pin, bool level, double t, AvrPinDriver&) override {
      EXPECT_EQ(pin.port, 'B');
      EXPECT_EQ(pin.bit, 0);
      changes.emplace_back(t, level);
    }
    [[nodiscard]] double next_event() const override {
      return woke < 0 ? wake : std::numeric_limits<double>::infinity();
    }
    void on_event(double t, AvrPinDriver&) override { woke = t; }
  };
  auto fw = AvrFirmware::load(kElf);
  DirProbe probe;
  fw->attach(probe);
  const double counts[4] = {0, 0, 0, 0};
  double t = 0;
  auto run = [&](double seconds) {
    for (const double end = t + seconds; t < end - 1e-9;) {
      t += 0.001;
      fw->run_until(t, counts);
    }
  };
  run(0.3);
  EXPECT_NEAR(probe.woke, 0.25, 1e-6);  // within a few instructions of its time
  ASSERT_FALSE(probe.changes.empty());
  EXPECT_TRUE(probe.changes.back().second);  // at rest: duty 0 counts as positive
  for (char c : std::string("V 100 0 0\n")) fw->receive(static_cast<uint8_t>(c));
  run(0.2);
  ASSERT_GE(probe.changes.size(), 2u);
  EXPECT_FALSE(probe.changes.back().second);
  EXPECT_GT(probe.changes.back().first, 0.3);         // after the line arrived
  EXPECT_LT(probe.changes.back().first, 0.3 + 0.02);  // within two ticks of it
  int16_t duty[4];
  fw->pwm(duty);
  EXPECT_LT(duty[2], 0);  // the pin and the duty the runner reads agree
  EXPECT_GT(duty[0], 0);
  EXPECT_NE(fw->take_output().find("ok"), std::string::npos);
}
