#include "sim/sonar_bus_model.hpp"

#include <algorithm>
#include <cmath>

namespace mecanum::sim {

SonarBusModel::SonarBusModel(const SonarBusConfig& cfg) : cfg_(cfg) {
  decoder_.reset();
}

bool SonarBusModel::master_send(const std::uint8_t* bytes, std::size_t n, double t) {
  if (t < master_free_t_) return false;
  for (std::size_t k = 0; k < n; ++k)
    to_sensors_.emplace_back(t + static_cast<double>(k + 1) * byte_time(), bytes[k]);
  master_free_t_ = t + static_cast<double>(n) * byte_time();
  return true;
}

bool SonarBusModel::master_read(std::uint8_t& byte, double t) {
  advance(t);
  if (to_master_.empty() || to_master_.front().first > t) return false;
  byte = to_master_.front().second;
  to_master_.pop_front();
  return true;
}

void SonarBusModel::advance(double t) {
  mecanum_fw::SonarFrame f{};
  while (!to_sensors_.empty() && to_sensors_.front().first <= t) {
    const auto [arrival, byte] = to_sensors_.front();
    to_sensors_.pop_front();
    if (decoder_.feed(byte, f)) on_frame(f, arrival);
  }
}

void SonarBusModel::sensors_hear(std::uint8_t byte, double t) {
  advance(t);
  mecanum_fw::SonarFrame f{};
  if (decoder_.feed(byte, f)) on_frame(f, t);
}

bool SonarBusModel::take_answer(std::uint8_t& byte, double& start) {
  if (to_master_.empty()) return false;
  byte = to_master_.front().second;
  start = to_master_.front().first - byte_time();
  to_master_.pop_front();
  return true;
}

void SonarBusModel::on_frame(const mecanum_fw::SonarFrame& f, double t) {
  if (listener_) listener_(f, t);
  const int i = f.address - mecanum_fw::kSonarFirstAddress;
  if (i < 0 || i >= mecanum_fw::kSonarCount || !echo_ || f.length != 0) return;
  Sensor& s = sensors_[i];
  if (f.command == mecanum_fw::kSonarTrigger) {
    const std::optional<double> range = echo_(f.address, t);  // measured at the ping
    s.broken = range && std::isnan(*range);
    s.measured = true;
    s.ready_t = t + cfg_.measure_s;
    s.cm = mecanum_fw::kSonarNoEcho;
    if (range && !s.broken) {
      // Whole cm, as the sensor reports; a range it cannot encode is no echo.
      const double cm = std::round(*range / 10.0);
      if (cm >= 0 && cm < mecanum_fw::kSonarNoEcho) s.cm = static_cast<std::uint16_t>(cm);
    }
  } else if (f.command == mecanum_fw::kSonarGetDist && s.measured && !s.broken) {
    // Never before the measurement is done.
    answer(f.address, s.cm, std::max(t + cfg_.reply_latency_s, s.ready_t));
  }
}

void SonarBusModel::answer(std::uint8_t address, std::uint16_t cm, double start) {
  const std::uint8_t data[2] = {static_cast<std::uint8_t>(cm >> 8),
                                static_cast<std::uint8_t>(cm & 0xFF)};
  std::uint8_t frame[mecanum_fw::kSonarMaxFrame];
  const std::uint8_t n =
      mecanum_fw::sonar_encode(frame, address, mecanum_fw::kSonarGetDist, data, 2);
  start = std::max(start, bus_free_t_);
  for (std::uint8_t k = 0; k < n; ++k)
    to_master_.emplace_back(start + static_cast<double>(k + 1) * byte_time(), frame[k]);
  bus_free_t_ = start + static_cast<double>(n) * byte_time();
}

}  // namespace mecanum::sim
