#include "sim/lockstep_world.hpp"

#include <cmath>

namespace mecanum::sim {
namespace {

VehicleModelConfig vehicle_config(const WorldConfig& cfg) {
  VehicleModelConfig v = cfg.vehicle;
  v.seed = cfg.seed * 4 + 1;  // independent streams per model, all from one seed
  v.ideal = v.ideal || cfg.ideal;
  return v;
}

}  // namespace

WorldConfig WorldConfig::ideal_world(std::uint64_t seed) {
  WorldConfig c;
  c.seed = seed;
  c.ideal = true;
  c.tracker = TrackerNoise::ideal();
  c.link = LinkConfig::ideal();
  return c;
}

LockstepWorld::LockstepWorld(const Scene& scene, const WorldConfig& cfg)
    : scene_(scene),
      space_(ConfigurationSpace::vehicle_outline(scene)),
      vehicle_(vehicle_config(cfg), &space_, scene.start),
      tracker_(cfg.ideal ? TrackerNoise::ideal() : cfg.tracker, cfg.mount, cfg.seed * 4 + 2),
      to_vehicle_(cfg.ideal ? LinkConfig::ideal() : cfg.link, cfg.seed * 4 + 3),
      to_host_(cfg.ideal ? LinkConfig::ideal() : cfg.link, cfg.seed * 4 + 4),
      default_dropout_(cfg.ideal ? 0.0 : cfg.tracker.dropout) {
  tracker_.observe(0.0, vehicle_.pose());
}

void LockstepWorld::host_write(const std::string& bytes) {
  for (char c : bytes) to_vehicle_.send(now(), static_cast<uint8_t>(c));
}

std::string LockstepWorld::host_read() {
  std::string t;
  t.swap(host_inbox_);
  return t;
}

void LockstepWorld::advance(double seconds) {
  const auto steps = static_cast<long>(std::lround(seconds / 0.001));
  uint8_t b = 0;
  for (long k = 0; k < steps; ++k) {
    while (to_vehicle_.receive(now(), b)) vehicle_.receive(static_cast<char>(b));
    vehicle_.step();
    for (char c : vehicle_.take_output()) to_host_.send(now(), static_cast<uint8_t>(c));
    while (to_host_.receive(now(), b)) host_inbox_ += static_cast<char>(b);
    tracker_.observe(now(), vehicle_.pose());
  }
}

}  // namespace mecanum::sim
