#include "sim/shared_hall.hpp"

namespace mecanum::sim {

SharedHall::SharedHall(std::vector<std::string> names, double vehicle_radius)
    : names_(std::move(names)),
      radius_(vehicle_radius),
      slots_(std::make_unique<Slot[]>(names_.size())) {}

void SharedHall::publish(std::size_t slot, const Pose2& pose) {
  if (slot >= names_.size()) return;
  Slot& s = slots_[slot];
  const std::lock_guard<std::mutex> lock(s.mutex);
  s.published = true;
  s.centre = pose.position();
}

void SharedHall::others(std::size_t self, std::vector<VehicleDisc>& out) const {
  out.clear();
  for (std::size_t i = 0; i < names_.size(); ++i) {
    if (i == self) continue;
    const Slot& s = slots_[i];
    const std::lock_guard<std::mutex> lock(s.mutex);
    if (s.published) out.push_back({s.centre, radius_, i});
  }
}

}  // namespace mecanum::sim
