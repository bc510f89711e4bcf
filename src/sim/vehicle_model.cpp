#include "sim/vehicle_model.hpp"

#include <cmath>

#include <fmt/format.h>

#include "core/frames.hpp"

namespace mecanum::sim {

VehicleModel::VehicleModel(const VehicleModelConfig& cfg, const ConfigurationSpace* space,
                           const Pose2& start)
    : cfg_(cfg), space_(space), rng_(cfg.seed), pose_(start) {
  mecanum_fw::Settings s;
  mecanum_fw::settings_defaults(s);
  s.counts_per_rev = static_cast<uint32_t>(std::lround(cfg.counts_per_rev));
  core_.begin(s, 0);
  steps_per_tick_ =
      std::max(1, static_cast<int>(std::lround(mecanum_fw::kTickMs * 1e-3 / cfg.physics_dt)));
}

void VehicleModel::receive(char c) {
  const auto now = static_cast<uint32_t>(std::lround(time() * 1e3));
  // As the AVR's main loop: no byte while the reply queue is full (the sink
  // here has unbounded room, so writing the queue out empties it).
  if (!core_.accepting()) {
    while (core_.poll(now, out_)) {
    }
  }
  core_.receive(c, now);
}

std::string VehicleModel::take_output() {
  std::string t;
  t.swap(out_.text);
  return t;
}

void VehicleModel::step() {
  const double dt = cfg_.physics_dt;
  // Motors: each channel follows its PWM with a first-order lag (exact discretisation).
  const double alpha = 1.0 - std::exp(-dt / cfg_.motor_tau);
  for (std::size_t i = 0; i < 4; ++i) {
    const double target = collided() || blocked_ ? 0.0 : pwm_[i] / 255.0 * cfg_.max_wheel_speed;
    wheel_[i] = blocked_ ? 0.0 : wheel_[i] + alpha * (target - wheel_[i]);
    encoder_[i] += wheel_[i] * dt * cfg_.counts_per_rev / (kPi * cfg_.geometry.wheel_diameter);
  }
  // Body: least-squares twist of the wheels, with slip.
  Twist2 body = forward_kinematics(cfg_.geometry, wheel_);
  if (!cfg_.ideal) {
    body.vx *= 1.0 + cfg_.slip_sigma * unit_(rng_);
    body.vy *= cfg_.sideways_efficiency * (1.0 + cfg_.slip_sigma * unit_(rng_));
    body.omega *= 1.0 + cfg_.slip_sigma * unit_(rng_);
  }
  if (!collided()) {
    const Pose2 next = integrate(pose_, body, dt);
    if (space_ && !space_->point_free(next.position())) {
      collision_ = fmt::format("collision at ({:.1f}, {:.1f}) mm: the vehicle {}", next.x, next.y,
                               space_->explain(next.position()));
      body = {};
    } else {
      pose_ = next;
    }
  }
  twist_ = collided() ? Twist2{} : body;
  ++steps_;
  if (steps_ % static_cast<std::uint64_t>(steps_per_tick_) == 0) {
    int32_t counts[4];
    for (int i = 0; i < 4; ++i) counts[i] = static_cast<int32_t>(std::floor(encoder_[i]));
    core_.tick(static_cast<uint32_t>(std::lround(time() * 1e3)), counts, pwm_);
  }
  // As the AVR main loop between ticks: the sonar bus is served, the newest
  // motion line takes effect once the link is quiet; replies (unbounded room
  // here) are written at once.
  const auto now_ms = static_cast<uint32_t>(std::lround(time() * 1e3));
  sonar_wire_.bus = &sonar_bus_;  // here, not once: the model may have been moved
  sonar_wire_.t = time();
  core_.sonar().poll(now_ms, sonar_wire_);
  while (core_.poll(now_ms, out_)) {
  }
}

}  // namespace mecanum::sim
