#include "sim/link_model.hpp"

#include <algorithm>

namespace mecanum::sim {

void LinkModel::send(double t, uint8_t byte) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double on_wire = 10.0 / cfg_.baud;  // start + 8 data + stop bits
  const double departed = std::max(t, line_free_) + on_wire;
  line_free_ = departed;
  const double latency = cfg_.latency_min + u(rng_) * (cfg_.latency_max - cfg_.latency_min);
  const double lose = u(rng_), corrupt = u(rng_);
  const int bit = static_cast<int>(u(rng_) * 8) & 7;
  if (lose < cfg_.loss) return;
  if (corrupt < cfg_.corruption) byte = static_cast<uint8_t>(byte ^ (1u << bit));
  last_arrival_ = std::max(last_arrival_, departed + latency);  // a serial link keeps order
  queue_.push_back({last_arrival_, byte});
}

bool LinkModel::receive(double t, uint8_t& byte) {
  if (queue_.empty() || queue_.front().arrival > t) return false;
  byte = queue_.front().byte;
  queue_.pop_front();
  return true;
}

}  // namespace mecanum::sim
