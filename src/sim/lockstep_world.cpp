#include "sim/lockstep_world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <fmt/format.h>

namespace mecanum::sim {
namespace {

/// Physics steps (1 ms) between exchanges with the hall: 10 ms, the firmware's
/// tick; a vehicle at 200 mm/s moves 2 mm in that time.
constexpr std::uint64_t kHallSteps = 10;

/// An independent stream for the sonars (not seed * 4 + k: the fleet gives
/// vehicle i the seed s + i, and those streams would overlap).
std::uint64_t sonar_seed(std::uint64_t seed) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    0x50u};
  std::uint32_t out[2];
  seq.generate(out, out + 2);
  return (static_cast<std::uint64_t>(out[0]) << 32) | out[1];
}

const char* kind(const Obstacle& o) {
  return std::holds_alternative<CircleObstacle>(o) ? "circle" : "polygon";
}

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
      sonar_(scene, cfg.ideal ? SonarNoise::ideal() : cfg.sonar, sonar_seed(cfg.seed)),
      hall_(cfg.hall),
      hall_slot_(cfg.hall_slot),
      default_dropout_(cfg.ideal ? 0.0 : cfg.tracker.dropout) {
  tracker_.observe(0.0, vehicle_.pose());
  for (const DynamicObstacle& d : scene_.dynamic_obstacles)
    dynamic_bounds_.push_back(bounding_circle(d.shape));
  if (!scene_.dynamic_obstacles.empty() || hall_)
    vehicle_.set_contact_check([this](Vec2 c, double t) { return contact(c, t); });
  vehicle_.set_sonar_echo(
      [this](std::uint8_t address, double t) { return sonar_echo(address, t); });
  share_with_hall();
}

void LockstepWorld::share_with_hall() {
  if (!hall_) return;
  hall_->publish(hall_slot_, vehicle_.pose());
  hall_->others(hall_slot_, others_);
}

std::string LockstepWorld::contact(Vec2 centre, double t) const {
  const double r = scene_.vehicle_radius;
  for (std::size_t i = 0; i < scene_.dynamic_obstacles.size(); ++i) {
    const DynamicObstacle& d = scene_.dynamic_obstacles[i];
    const auto o = d.at(t);
    if (!o) continue;
    // Polygons stand still: their bounding circle skips the edge loop while far away.
    const BoundingCircle& b = dynamic_bounds_[i];
    if (std::holds_alternative<PolygonObstacle>(*o) && (centre - b.centre).norm() > b.r + r)
      continue;
    const double gap = obstacle_distance(*o, centre) - r;
    if (gap <= 0)
      return fmt::format("touches dynamic obstacle {}{} ({}) by {:.1f} mm at t = {:.3f} s", i,
                         d.name.empty() ? "" : " '" + d.name + "'", kind(*o), -gap, t);
  }
  for (const VehicleDisc& v : others_) {
    const double gap = (centre - v.centre).norm() - r - v.r;
    if (gap <= 0)
      return fmt::format("touches vehicle {} of the fleet by {:.1f} mm at t = {:.3f} s",
                         hall_->name(v.slot), -gap, t);
  }
  return {};
}

std::optional<double> LockstepWorld::sonar_echo(std::uint8_t address, double t) {
  // No such sensor on this vehicle (scene `sonars: []`, another address) or one past its
  // fail_at: nothing answers on the bus, which the bus model hears as NaN.
  const auto& mounts = sonar_.sonars();
  const auto it = std::find_if(mounts.begin(), mounts.end(),
                               [&](const SonarMount& m) { return m.address == address; });
  if (it == mounts.end() || t >= it->fail_at) return std::numeric_limits<double>::quiet_NaN();
  return sonar_.ping(address, vehicle_.pose(), t, others_);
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
    if (hall_ && ++hall_steps_ % kHallSteps == 0) share_with_hall();
  }
}

}  // namespace mecanum::sim
