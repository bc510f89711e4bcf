#include "sim/sonar_pin_bus.hpp"

#include <algorithm>
#include <limits>

namespace mecanum::sim {
namespace {
/// The first instructions after power-on belong to simavr's reset: the idle level goes on
/// the bus after them, long before the firmware first listens (its set-up takes ms).
constexpr double kIdleAt = 50e-6;
/// The runner calls on_event at the first whole cycle at or after next_event(): a time that
/// may round to a hair before it.
constexpr double kDue = 1e-9;
}  // namespace

SonarPinBus::SonarPinBus(const SonarBusConfig& cfg) : bus_(cfg), bit_(1.0 / cfg.baud) {}

void SonarPinBus::on_pin(AvrPin pin, bool level, double t, AvrPinDriver&) {
  if (pin.port == kDirection.port && pin.bit == kDirection.bit) {
    if (level && !avr_drives_) line_ = true;  // the firmware puts the idle level out first
    avr_drives_ = level;
    return;
  }
  // D6 while the transceiver receives is the sensors' (this bus's own drive): not the AVR's.
  if (!avr_drives_ || level == line_) return;
  line_ = level;
  if (!start_) {
    if (level) return;
    start_ = t;
    edges_.assign(1, {t, false});
    return;
  }
  edges_.emplace_back(t, level);
}

double SonarPinBus::next_event() const {
  double e = std::numeric_limits<double>::infinity();
  if (!idle_driven_) e = kIdleAt;
  if (start_) e = std::min(e, *start_ + 9.5 * bit_);  // the middle of the stop bit
  if (!drive_.empty()) e = std::min(e, drive_.front().first);
  return e;
}

bool SonarPinBus::level_at(double s) const {
  bool v = true;
  for (const auto& [when, level] : edges_) {
    if (when > s) break;
    v = level;
  }
  return v;
}

void SonarPinBus::decode_byte() {
  const double start = *start_;
  int byte = 0;
  for (int k = 0; k < 8; ++k) byte |= (level_at(start + (1.5 + k) * bit_) ? 1 : 0) << k;
  if (!level_at(start + 9.5 * bit_)) {
    ++framing_errors_;  // the sensors' UART drops it; the frame's checksum fails
  } else {
    ++bytes_heard_;
    bus_.sensors_hear(static_cast<std::uint8_t>(byte), start + 10 * bit_);
  }
  // A start bit already seen after this stop bit's middle begins the next byte.
  const double after = start + 9.5 * bit_;
  start_.reset();
  for (std::size_t i = 1; i < edges_.size(); ++i) {
    if (edges_[i].first > after && !edges_[i].second && edges_[i - 1].second) {
      start_ = edges_[i].first;
      edges_.erase(edges_.begin(), edges_.begin() + static_cast<long>(i));
      return;
    }
  }
  edges_.clear();
}

void SonarPinBus::on_event(double t, AvrPinDriver& driver) {
  t += kDue;
  if (!idle_driven_ && t >= kIdleAt) {
    driver.drive(kData, true);
    idle_driven_ = true;
  }
  if (start_ && t >= *start_ + 9.5 * bit_) decode_byte();
  // The sensors' answers, queued by the frame just heard: 8N1, LSB first.
  std::uint8_t byte = 0;
  double begin = 0;
  while (bus_.take_answer(byte, begin)) {
    begin = std::max({begin, t, drive_until_});
    drive_until_ = begin + 10 * bit_;
    drive_.emplace_back(begin, false);
    for (int j = 0; j < 8; ++j) drive_.emplace_back(begin + (1 + j) * bit_, ((byte >> j) & 1) != 0);
    drive_.emplace_back(begin + 9 * bit_, true);
  }
  while (!drive_.empty() && drive_.front().first <= t) {
    driver.drive(kData, drive_.front().second);
    drive_.pop_front();
  }
}

}  // namespace mecanum::sim
