#pragma once
// Several simulated vehicles in one hall (mecanum fleet-sim): each vehicle's
// world publishes its true pose here and sees the others as moving discs
// (collisions, sonar echoes). Every vehicle is simulated by its own thread, so
// the hall is shared: a publish or a read holds one slot's mutex only to copy
// a pose, never across I/O or another lock, so no vehicle's simulation step
// waits on another's for longer than that copy.

#include <cstddef>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/pose2.hpp"

namespace mecanum::sim {

/// Another vehicle as a world sees it: a disc at its true position.
struct VehicleDisc {
  Vec2 centre;
  double r = 0;          ///< mm
  std::size_t slot = 0;  ///< whose it is (index into the hall)
};

class SharedHall {
 public:
  /// One slot per vehicle, named for messages ("sim-002"); all discs of `vehicle_radius`.
  SharedHall(std::vector<std::string> names, double vehicle_radius);

  [[nodiscard]] std::size_t size() const { return names_.size(); }
  [[nodiscard]] const std::string& name(std::size_t slot) const { return names_.at(slot); }
  /// The vehicle in `slot` is at `pose` (true pose, world frame) now.
  void publish(std::size_t slot, const Pose2& pose);
  /// Replaces `out` with the discs of every vehicle except `self` that has published.
  void others(std::size_t self, std::vector<VehicleDisc>& out) const;

 private:
  struct Slot {
    mutable std::mutex mutex;
    bool published = false;
    Vec2 centre;
  };
  std::vector<std::string> names_;
  double radius_;
  std::unique_ptr<Slot[]> slots_;  // mutexes do not move: a fixed array
};

}  // namespace mecanum::sim
