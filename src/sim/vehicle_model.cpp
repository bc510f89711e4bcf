#include "sim/vehicle_model.hpp"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "core/frames.hpp"

namespace mecanum::sim {

VehicleModel::VehicleModel(const VehicleModelConfig& cfg, const ConfigurationSpace* space,
                           const Pose2& start)
    : cfg_(cfg),
      space_(space),
      firmware_(make_vehicle_firmware(cfg.firmware_elf, cfg.counts_per_rev)),
      rng_(cfg.seed),
      pose_(start) {}

const mecanum_fw::VehicleCore& VehicleModel::firmware() const {
  const auto* core = firmware_->host_core();
  if (!core)
    throw std::logic_error("the vehicle runs " + firmware_->describe() + ", not the host core");
  return *core;
}

void VehicleModel::receive(char c) {
  firmware_->receive(static_cast<uint8_t>(c));
}

std::string VehicleModel::take_output() {
  return firmware_->take_output();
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
    std::string contact;
    if (space_ && !space_->point_free(next.position())) {
      contact = space_->explain(next.position());
    } else if (contact_) {
      contact = contact_(next.position(), time() + dt);
      if (!contact.empty() && std::hypot(body.vx, body.vy) <= kRestSpeed) {
        ++contact_steps_at_rest_;  // run into while at rest: not the vehicle's collision
        contact.clear();
      }
    }
    if (!contact.empty()) {
      collision_ =
          fmt::format("collision at ({:.1f}, {:.1f}) mm: the vehicle {}", next.x, next.y, contact);
      body = {};
    } else {
      pose_ = next;
    }
  }
  twist_ = collided() ? Twist2{} : body;
  ++steps_;
  // The firmware runs through this step while the encoders turn; the motors
  // take its new duty from the next step on.
  firmware_->run_until(time(), encoder_);
  firmware_->pwm(pwm_);
}

}  // namespace mecanum::sim
