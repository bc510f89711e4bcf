#pragma once
// Fixtures for tests of the simulated lab itself (test_sim, test_sim_obstacles,
// test_pil): an empty hall and a host that keeps the firmware's watchdog fed.

#include <cmath>
#include <string>

#include "planning/scene.hpp"
#include "sim/lockstep_world.hpp"

namespace mecanum::testing {

/// A 6 m x 6 m hall without obstacles: the vehicle (r 275 mm) at the origin,
/// the goal 1 m ahead. For tests about the vehicle, not about planning.
inline Scene open_hall() {
  Scene s;
  s.name = "open";
  s.workspace = {-3000, 3000, -3000, 3000};
  s.vehicle_radius = 275;
  s.start = {0, 0, 0};
  s.goal = {1000, 0, 0};
  return s;
}

/// Sends `line` every 100 ms for `seconds` (the host keeps the watchdog fed).
inline void drive(sim::LockstepWorld& w, const std::string& line, double seconds) {
  for (int k = 0; k < static_cast<int>(std::lround(seconds * 10)); ++k) {
    w.host_write(line);
    w.advance(0.1);
  }
}

}  // namespace mecanum::testing
