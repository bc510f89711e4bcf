#pragma once
// The main job in real time against a tracker (HTTP) and a vehicle (serial):
// what `mecanum run` does with the lab, and `mecanum demo` with sim-world.

#include <atomic>
#include <functional>
#include <string>

#include "runtime/lockstep_run.hpp"

namespace mecanum {

struct RealtimeOptions {
  RunOptions run;
  std::string tracker_url = "http://127.0.0.1:1201";
  double body_tolerance = 10.0;  ///< mm around body_distance
  std::string serial = "/dev/rfcomm0";
  int baud = 57600;
  bool legacy = false;  ///< the thesis' firmware: SPEED:RAD:OMEGA lines, no replies to watch
  double first_pose_timeout = 3.0;  ///< s to wait for the tracker to see the vehicle
};

/// Live progress, called about every 100 ms from the loop (t, progress 0..1, speed, error).
using ProgressFn = std::function<void(double t, double progress, double speed, double error)>;

/// Runs until the goal, a fault, or `abort` (Ctrl-C) — always ending with a stop command.
RunResult run_realtime(const Scene& scene, const RealtimeOptions& options,
                       const std::atomic<bool>& abort, const ProgressFn& progress = {});

}  // namespace mecanum
