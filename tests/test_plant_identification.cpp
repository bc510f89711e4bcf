// Plant identification (control/plant_identification): logs of the simulated
// lab with deliberately changed plant parameters, written as the session
// report's log.csv and read back; identify must recover each parameter within
// a stated tolerance of the SIMULATOR'S configuration (never of its own output).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include <fmt/format.h>

#include "control/plant_identification.hpp"
#include "service/session_report.hpp"
#include "service_rig.hpp"
#include "sweep.hpp"

using namespace mecanum;
using namespace mecanum::testing;

namespace {

/// Drives the thesis lab's goal and back (forward, sideways and turning) in a
/// simulated lab changed by `world`, writes the report and identifies from
/// its log.csv.
PlantModel identify_run(const std::string& name, std::uint64_t seed,
                        const std::function<void(sim::WorldConfig&)>& world) {
  const Scene scene = load_test_scene("thesis-lab");
  ServiceRig rig(scene, seed, false, 1e9, {}, world);
  rig.start();
  for (const Pose2& goal : {scene.goal, scene.start}) {
    const auto r = rig.svc().submit({goal, {}});
    EXPECT_TRUE(r.ok()) << r.message;
    const auto m = rig.wait_mission(r.mission_id);
    EXPECT_EQ(m.status, service::MissionStatus::kReached) << m.end_reason;
  }
  rig.svc().shutdown();
  const std::string dir = (std::filesystem::temp_directory_path() /
                           fmt::format("mecanum-identify-{}-{}-{}", name, seed, ::getpid()))
                              .string();
  const auto& log = rig.svc().log();
  const auto metrics = service::evaluate_session(scene, log, rig.svc().history());
  const auto w = service::write_session_report(dir, scene, log, metrics);
  EXPECT_TRUE(w) << w.error();
  std::ifstream in(dir + "/log.csv");
  auto parsed = parse_plant_log(in);
  std::filesystem::remove_all(dir);
  EXPECT_TRUE(parsed) << parsed.error();
  if (!parsed) return {};
  auto model = identify_plant(*parsed, MecanumConfig::nexus_vendor());
  EXPECT_TRUE(model) << model.error();
  if (!model) return {};
  const PlantModel& p = *model;
  std::printf(
      "%s seed %llu: round trip %.1f ms, radio %.1f ms, lag %.1f ms, motor %.1f ms, cmd->tracker "
      "%.1f ms, tracker %.1f ms, slip %.3f %.3f %.3f, ramp %.0f%s\n",
      name.c_str(), static_cast<unsigned long long>(seed), 1e3 * p.round_trip,
      1e3 * p.radio_latency, 1e3 * p.wheel_lag, 1e3 * p.motor_tau, 1e3 * p.command_to_tracker,
      1e3 * p.tracker_latency, p.forward_efficiency, p.sideways_efficiency, p.rotation_efficiency,
      p.ramp_accel, p.ramp_reached ? "" : " (not reached)");
  return p;
}

/// What the simulator was configured with, and the tolerances identify must meet.
struct ConfiguredPlant {
  double motor_tau = 0.05, latency_min = 0.010, latency_max = 0.030, tracker_latency = 0.020,
         sideways = 0.92;
};

void expect_recovered(const PlantModel& p, const ConfiguredPlant& e, const std::string& what) {
  // The motor's lag inside the firmware's speed loop: the encoders resolve
  // 10 mm/s per tick, so a 25 s log pins it to about +-35 %.
  EXPECT_NEAR(p.motor_tau, e.motor_tau, 0.35 * e.motor_tau + 0.005) << what;
  // The radio: bytes keep their order, so a line's last byte arrives close to
  // the slowest latency of the range; within the configured range, 5 ms slack.
  EXPECT_GE(p.radio_latency, e.latency_min - 0.005) << what;
  EXPECT_LE(p.radio_latency, e.latency_max + 0.005) << what;
  // The tracker: the configured latency plus the service's 10 ms polling (5 ms
  // on average), within 10 ms.
  EXPECT_NEAR(p.tracker_latency, e.tracker_latency + 0.005, 0.010) << what;
  // Slip: the rollers' sideways loss within 0.02, no forward loss.
  EXPECT_NEAR(p.sideways_efficiency, e.sideways, 0.02) << what;
  EXPECT_NEAR(p.forward_efficiency, 1.0, 0.02) << what;
  EXPECT_NEAR(p.rotation_efficiency, 1.0, 0.03) << what;
}

}  // namespace

TEST(PlantIdentification, RecoversTheDefaultSimulatedPlant) {
  for (std::uint64_t seed = 1; seed <= static_cast<std::uint64_t>(sweep(3)); ++seed)
    expect_recovered(identify_run("default", seed, {}), {}, fmt::format("seed {}", seed));
}

TEST(PlantIdentification, RecoversAChangedMotorLag) {
  for (double tau : {0.03, 0.10}) {
    ConfiguredPlant e;
    e.motor_tau = tau;
    const PlantModel p =
        identify_run("motor", 1, [tau](sim::WorldConfig& w) { w.vehicle.motor_tau = tau; });
    expect_recovered(p, e, fmt::format("motor tau {}", tau));
  }
}

TEST(PlantIdentification, RecoversAChangedRadioAndTracker) {
  struct Case {
    double lo, hi, tracker;
  };
  for (const Case c : {Case{0.0, 0.0, 0.0}, Case{0.040, 0.060, 0.020}, Case{0.010, 0.030, 0.060}}) {
    ConfiguredPlant e;
    e.latency_min = c.lo;
    e.latency_max = c.hi;
    e.tracker_latency = c.tracker;
    const PlantModel p = identify_run("timing", 2, [c](sim::WorldConfig& w) {
      w.link.latency_min = c.lo;
      w.link.latency_max = c.hi;
      w.tracker.latency_s = c.tracker;
    });
    expect_recovered(p, e, fmt::format("radio {}-{} s, tracker {} s", c.lo, c.hi, c.tracker));
  }
}

TEST(PlantIdentification, RecoversAChangedSidewaysLoss) {
  ConfiguredPlant e;
  e.sideways = 0.80;
  const PlantModel p = identify_run(
      "sideways", 3, [](sim::WorldConfig& w) { w.vehicle.sideways_efficiency = 0.80; });
  expect_recovered(p, e, "sideways efficiency 0.8");
}

namespace {

const char* kHeader =
    "t,mode,mission,x_true,y_true,phi_true,x_est,y_est,phi_est,x_ref,y_ref,phi_ref,vx_cmd,vy_cmd,"
    "omega_cmd,x_tracker,y_tracker,phi_tracker,t_telemetry,vx_ramped,vy_ramped,omega_ramped,"
    "wheel_1,wheel_2,wheel_3,wheel_4,x_odometry,y_odometry,phi_odometry\n";

std::string parse_error(const std::string& text) {
  std::istringstream in(text);
  auto r = parse_plant_log(in);
  return r ? std::string() : r.error();
}

}  // namespace

TEST(PlantIdentification, RefusesBadLogsWithAClearMessage) {
  const std::string row = "0.01,moving,1,,,,0,0,0,0,0,0,10,0,0,,,,,,,,,,,,,,\n";
  EXPECT_EQ(parse_error(std::string(kHeader) + row), "");
  EXPECT_NE(parse_error("").find("empty"), std::string::npos);
  EXPECT_NE(parse_error("t,vx_cmd\n1,2\n").find("lacks the column(s) vy_cmd"), std::string::npos);
  EXPECT_NE(parse_error(std::string(kHeader) + "0.01,moving,1\n").find("row 2: 3 fields"),
            std::string::npos);
  EXPECT_NE(
      parse_error(std::string(kHeader) + "0.01,moving,1,,,,0,0,0,0,0,0,nan,0,0,,,,,,,,,,,,,,\n")
          .find("row 2, column vx_cmd: 'nan' is not finite"),
      std::string::npos);
  EXPECT_NE(
      parse_error(std::string(kHeader) + "0.01,moving,1,,,,0,0,0,0,0,0,1e999,0,0,,,,,,,,,,,,,,\n")
          .find("not finite"),
      std::string::npos);
  EXPECT_NE(
      parse_error(std::string(kHeader) + "0.01,moving,1,,,,0,0,0,0,0,0,12x,0,0,,,,,,,,,,,,,,\n")
          .find("'12x' is not a number"),
      std::string::npos);
  EXPECT_NE(parse_error(std::string(kHeader) + "0.01,moving,1,,,,0,0,0,0,0,0,,0,0,,,,,,,,,,,,,,\n")
                .find("column vx_cmd: empty"),
            std::string::npos);
  EXPECT_NE(
      parse_error(std::string(kHeader) + "0.02,moving,1,,,,0,0,0,0,0,0,1,0,0,,,,,,,,,,,,,,\n" + row)
          .find("time goes backwards"),
      std::string::npos);
  EXPECT_NE(parse_error(std::string(kHeader) + std::string(5000, '1') + "\n").find("too long"),
            std::string::npos);
  // Parsed, but too little to tell: identify says how much it needs.
  std::istringstream in(std::string(kHeader) + row + row);
  auto log = parse_plant_log(in);
  ASSERT_TRUE(log) << log.error();
  auto m = identify_plant(*log, MecanumConfig::nexus_vendor());
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().find("too short"), std::string::npos) << m.error();
}
