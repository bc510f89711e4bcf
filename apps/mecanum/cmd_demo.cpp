// mecanum demo: the main job on the demo scene.
//
// Until the simulator and the runtime land (see docs/architecture.md), the demo
// runs the whole motion pipeline on an ideal kinematic vehicle: plan around
// the obstacles, build the synchronous trajectory through the path, close the
// pose-control loop at 100 Hz against a vehicle whose four wheels follow their
// commands with a first-order lag and the wheel speed limit, and write a report.
#include <fmt/format.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <memory>

#include "cli_util.hpp"
#include "commands.hpp"
#include "control/pose_controller.hpp"
#include "core/angle.hpp"
#include "core/frames.hpp"
#include "kinematics/mecanum.hpp"
#include "planning/planner.hpp"
#include "report/run_report.hpp"

namespace mecanum::cli {
namespace {

struct DemoOptions {
  std::string scene = std::string(MECANUM_SOURCE_DIR) + "/scenes/demo-hall.yaml";
  std::string report, planner = "visibility";
  double wheel_lag = 0.05;  ///< s, first-order time constant of each wheel
  double rate = 100.0;      ///< Hz, control loop
};

constexpr int kExitNoPath = 3, kExitNotReached = 4;

int run_demo(const DemoOptions& o) {
  require_positive(o.wheel_lag, "--wheel-lag");
  require_positive(o.rate, "--rate");
  const auto scene = load_scene(o.scene);
  if (!scene) throw UsageError(scene.error());
  fmt::print(
      "mecanum demo: scene '{}' ({:.0f} x {:.0f} mm, {} obstacles), kinematic vehicle preview\n",
      scene->name, scene->workspace.xmax - scene->workspace.xmin,
      scene->workspace.ymax - scene->workspace.ymin, scene->obstacles.size());

  // Plan with the safety margin; measure clearance against the vehicle outline alone.
  const ConfigurationSpace planning_space(*scene);
  Scene bare = *scene;
  bare.safety_margin = 0;
  const ConfigurationSpace vehicle_space(bare);
  PlannerOptions po;
  po.planner = o.planner;
  const PlanResult path =
      plan({&planning_space, scene->start.position(), scene->goal.position()}, po);
  if (path.status == PlanStatus::kNoPath) {
    std::fprintf(stderr, "mecanum demo: %s\n", path.message.c_str());
    return kExitNoPath;
  }
  if (!path.ok()) throw UsageError(path.message);
  fmt::print("  plan      {}: {} points, {:.0f} mm, {:.0f} us\n", path.planner, path.path.size(),
             path.length, path.total_time_us);

  TrajectoryRequest req{
      scene->start, {path.path.begin() + 1, path.path.end() - 1}, scene->goal, scene->limits};
  req.blend_radius = scene->blend_radius;
  req.blend_tolerance = scene->blend_tolerance;
  const auto traj = plan_trajectory(req);
  if (!traj) throw UsageError("trajectory: " + traj.error());
  fmt::print(
      "  trajectory {:.2f} s (translation {:.2f} s, rotation {:.2f} s), blends <= {:.0f} mm "
      "radius, "
      "<= {:.0f} mm from the path\n",
      traj->duration(), traj->translation_optimum(), traj->rotation_optimum(), req.blend_radius,
      req.blend_tolerance);

  // Closed loop on the kinematic vehicle, in simulated time.
  const MecanumConfig kin = MecanumConfig::nexus_vendor();
  const PoseControllerGains gains;
  const double dt = 1.0 / o.rate, settle_limit = 5.0, pos_tol = 5.0, head_tol = 0.01;
  Pose2 pose = scene->start;
  WheelSpeeds wheels{};
  std::vector<LogSample> log;
  const bool tty = isatty(STDOUT_FILENO) != 0;
  int next_report = 1;
  for (long k = 0;; ++k) {
    const double t = static_cast<double>(k) * dt;
    const TrajectoryState ref = traj->at(t);
    const PoseCommand cmd = pose_control(gains, kin, {ref.pose, ref.velocity}, pose);
    log.push_back({t, pose, pose, ref.pose, cmd.body});
    const double err = (pose.position() - ref.pose.position()).norm();
    const double progress =
        traj->path().length() > 0 ? ref.path_position / traj->path().length() : 1.0;
    if (tty) {
      fmt::print(
          "\r  driving   t {:6.2f} s  progress {:5.1f} %  speed {:5.0f} mm/s  error {:5.1f} mm", t,
          100 * progress, ref.velocity.linear().norm(), err);
      std::fflush(stdout);
    } else if (progress * 4 >= next_report) {
      fmt::print(
          "  driving   t {:6.2f} s  progress {:5.1f} %  speed {:5.0f} mm/s  error {:5.1f} mm\n", t,
          100 * progress, ref.velocity.linear().norm(), err);
      ++next_report;
    }
    const bool done = t >= traj->duration() &&
                      (pose.position() - scene->goal.position()).norm() <= pos_tol &&
                      std::abs(angle_diff(pose.phi, scene->goal.phi)) <= head_tol;
    if (done || t > traj->duration() + settle_limit) break;
    // Wheels follow their commands with a first-order lag (exact discretisation).
    const WheelSpeeds target = inverse_kinematics(kin, cmd.body);
    const double alpha = 1.0 - std::exp(-dt / o.wheel_lag);
    for (std::size_t i = 0; i < 4; ++i) wheels[i] += alpha * (target[i] - wheels[i]);
    pose = integrate(pose, forward_kinematics(kin, wheels), dt);
  }
  if (tty) fmt::print("\n");

  RunMetrics m = evaluate_run(log, *traj, scene->goal, vehicle_space, pos_tol, head_tol);
  m.stop_reason = m.reached ? "goal reached" : "goal not reached within the settle time";
  const std::string dir = o.report.empty() ? default_report_dir() : o.report;
  if (auto r = write_run_report(dir, *scene, vehicle_space, path.path, *traj, log, m); !r)
    throw UsageError(r.error());
  fmt::print(
      "  result    {}: final error {:.2f} mm / {:.4f} rad, tracking RMS {:.2f} mm (max {:.2f}), "
      "min clearance {:.0f} mm, {:.2f} s driven for {:.2f} s planned\n",
      m.stop_reason, m.final_position_error_mm, m.final_heading_error_rad, m.rms_tracking_error_mm,
      m.max_tracking_error_mm, m.min_clearance_mm, m.duration_s, m.planned_duration_s);
  fmt::print("  report    {}/ (metrics.json, log.csv, plan.svg/.png, run.svg/.png)\n", dir);
  return m.reached ? 0 : kExitNotReached;
}

}  // namespace

Command add_demo(CLI::App& parent) {
  auto o = std::make_shared<DemoOptions>();
  auto* app =
      parent.add_subcommand("demo", "Run the main job on the demo scene and write a report");
  app->add_option("--scene", o->scene, "scene file")->capture_default_str();
  app->add_option("--planner", o->planner, "path planner")
      ->check(CLI::IsMember(planner_names()))
      ->capture_default_str();
  app->add_option("--report", o->report, "report directory (default reports/<timestamp>)");
  app->add_option("--wheel-lag", o->wheel_lag, "wheel time constant of the preview vehicle, s")
      ->capture_default_str();
  app->add_option("--rate", o->rate, "control loop rate, Hz")->capture_default_str();
  return {app, [o] { return run_demo(*o); }};
}

}  // namespace mecanum::cli
