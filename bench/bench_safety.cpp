// Obstacle safety, host side (docs/safety.md, docs/benchmarks.md):
//  - echo to stop command: a status report line with a near echo parsed,
//    placed in the obstacle layer, the fields assessed, the braking reference
//    built (Trajectory::stop_at) — the work between the bytes arriving and the
//    stop being followed, without the tick's own wait (<= 10 ms);
//  - replanning from rest around 1..20 detected obstacles (the 50 ms deadline).
#include <benchmark/benchmark.h>

#include "io/vehicle_reply.hpp"
#include "planning/cspace.hpp"
#include "safety/detected_obstacles.hpp"
#include "safety/heading_sweep.hpp"
#include "safety/obstacle_layer.hpp"
#include "safety/safety_field.hpp"
#include "service/mission_planner.hpp"
#include "trajectory/trajectory.hpp"

using namespace mecanum;

namespace {

Scene hall() {
  Scene s;
  s.name = "bench-hall";
  s.workspace = {-3000, 3000, -1500, 1500};
  s.vehicle_radius = 275;
  s.safety_margin = 40;
  s.start = {-2200, 0, 0};
  s.goal = {2200, 0, 0};
  return s;
}

void BM_EchoToStopCommand(benchmark::State& state) {
  const Scene scene = hall();
  safety::ObstacleLayer layer(scene.sonars, {}, {});
  const safety::SafetyFieldConfig fields;
  auto traj = plan_trajectory({scene.start, {}, scene.goal, scene.limits});
  const std::string line =
      "<Run|V:200.0,0.0,0.000|W:200.0,200.0,200.0,200.0|C:1,2,3,4|O:0.0,0.0,0.000|R:0"
      "|U:0,400,0,0|UA:40,40,40,40>";
  double t = 10.0;
  for (auto _ : state) {
    t += 0.1;
    const io::Reply r = io::parse_reply(line);
    std::vector<safety::SonarReading> readings;
    for (const auto& s : r.status.sonar)
      readings.push_back(
          {s.kind == io::SonarReading::Kind::kRange    ? safety::SonarReading::Kind::kRange
           : s.kind == io::SonarReading::Kind::kNoEcho ? safety::SonarReading::Kind::kNoEcho
                                                       : safety::SonarReading::Kind::kDead,
           s.range_mm, s.age_s});
    const Pose2 pose{-1000, 0, 0};
    layer.add_report(t, readings, [&](double) { return pose; });
    layer.update(t, pose);
    const auto a =
        safety::assess(fields, {pose, {200, 0}, 275, 150, 200}, layer.points(), layer.views());
    benchmark::DoNotOptimize(a);
    auto stop = traj->stop_at(5.0);
    benchmark::DoNotOptimize(stop);
  }
}
BENCHMARK(BM_EchoToStopCommand)->Unit(benchmark::kMicrosecond);

void BM_ReplanAroundDetectedObstacles(benchmark::State& state) {
  Scene scene = hall();
  // N detected obstacles (arcs of 7 points) scattered over the hall, none on start or goal.
  std::vector<safety::ObstaclePoint> pts;
  const int n = static_cast<int>(state.range(0));
  for (int i = 0; i < n; ++i) {
    const double x = -1500 + 3000.0 * ((i * 37) % 20) / 19.0;
    const double y = -1000 + 2000.0 * ((i * 11) % 7) / 6.0;
    for (int k = 0; k < 7; ++k) pts.push_back({{x + 25.0 * k, y}, 0});
  }
  // Up to 64 circles (20 arcs), not the engine's 32. 100 mm around each point, not the
  // shipped 200: with it 10 and 20 of these arcs close the hall (no path), and the benchmark
  // is of a replan that finds one (docs/benchmarks.md).
  safety::DetectedObstacleConfig dc;
  dc.point_radius = 100.0;
  dc.max_obstacles = 64;
  scene.obstacles = safety::detected_obstacles(pts, scene.start.position(), 276.0, dc);
  const ConfigurationSpace space(scene), lead_in(scene, -20), drive(scene, -35);
  PlannerOptions o;
  o.planner = "visibility";
  const service::MissionPlanner planner{&scene, &space, &lead_in, &drive, o};
  service::PlanJob job;
  job.from.pose = scene.start;
  job.goal = scene.goal;
  job.max_time = 0.05;
  int ok = 0;
  for (auto _ : state) {
    const service::PlanOutcome out = planner(job);
    ok += out.ok;
    benchmark::DoNotOptimize(out);
  }
  state.counters["obstacles"] = static_cast<double>(scene.obstacles.size());
  state.counters["ok"] = ok / static_cast<double>(state.iterations());
}
BENCHMARK(BM_ReplanAroundDetectedObstacles)
    ->Arg(1)
    ->Arg(5)
    ->Arg(10)
    ->Arg(20)
    ->Unit(benchmark::kMillisecond);

/// The heading swing's shape for the sensors that see, chosen in the 100 Hz tick
/// when which sensors see changes (the left one dead: every candidate is tried).
void BM_ChooseSweepForADeadSensor(benchmark::State& state) {
  std::vector<safety::SonarView> views;
  for (const SonarMount& m : default_sonars()) {
    safety::SonarView v;
    v.mount = m;
    v.status = m.address == 0x13 ? safety::SonarStatus::kStale : safety::SonarStatus::kClear;
    views.push_back(v);
  }
  const safety::HeadingSweepConfig cfg;
  for (auto _ : state) benchmark::DoNotOptimize(safety::choose_sweep(cfg, views, 3.0, 2.5));
}
BENCHMARK(BM_ChooseSweepForADeadSensor)->Unit(benchmark::kMicrosecond);

}  // namespace
