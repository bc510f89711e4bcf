#pragma once
// The main job against the lockstep simulation (mecanum sim): plan from the
// tracker's first pose, build the trajectory, close the loop through the
// simulated tracker and radio link, in simulated time. Fast and repeatable.

#include <functional>
#include <string>
#include <vector>

#include "planning/planner.hpp"
#include "report/run_report.hpp"
#include "runtime/drive_loop.hpp"
#include "sim/lockstep_world.hpp"

namespace mecanum {

struct RunOptions {
  PlannerOptions planner = [] {
    PlannerOptions p;
    p.planner = "visibility";  // the optimum, deterministic; hugs arcs the blends follow smoothly
    return p;
  }();
  DriveConfig drive;
  double body_distance = 53.0;
  double tracker_latency = 0.020;  ///< s, assumed between capture and availability
  double stop_margin = 0.5;        ///< s simulated after a stop, to let the vehicle come to rest
};

struct RunResult {
  DriveStatus status = DriveStatus::kAborted;
  std::string message;
  std::vector<Vec2> path;
  std::optional<Trajectory> trajectory;
  std::vector<LogSample> log;
  RunMetrics metrics;
};

/// Plans the path from `start` to the scene's goal and the trajectory through
/// it (the part of a run before the wheels turn). Fills path and trajectory of
/// `r`, or its status and message.
bool prepare_drive(const Scene& scene, const Pose2& start, const RunOptions& options, RunResult& r);

/// Fills r.metrics from r.log once the drive ended (both runs share this).
void finish_metrics(const Scene& scene, const DriveConfig& drive, const DriveLoop& loop,
                    int dropouts, RunResult& r);

/// Runs the job on `world`. `fault` (optional) is called every tick with the
/// drive time and may change the world (fault injection in tests).
RunResult run_lockstep(sim::LockstepWorld& world, const RunOptions& options,
                       const std::function<void(double t, sim::LockstepWorld&)>& fault = {});

}  // namespace mecanum
