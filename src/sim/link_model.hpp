#pragma once
// One direction of the radio link (HC-05 Bluetooth serial): bytes leave at the
// UART's pace (10 bits per byte at the baud rate), arrive after a random
// latency (order kept, as on a serial link), and may be lost or corrupted
// for fault tests. Seeded.

#include <cstdint>
#include <deque>
#include <random>

namespace mecanum::sim {

struct LinkConfig {
  double baud = 57600;
  double latency_min = 0.010, latency_max = 0.030;  ///< s
  double loss = 0.0;                                ///< probability a byte is lost
  double corruption = 0.0;                          ///< probability a byte has one bit flipped
  static LinkConfig ideal() { return {57600, 0.0, 0.0, 0.0, 0.0}; }
};

class LinkModel {
 public:
  LinkModel(const LinkConfig& cfg, std::uint64_t seed) : cfg_(cfg), rng_(seed) {}
  /// Queues a byte written at time t.
  void send(double t, uint8_t byte);
  /// The next byte that has arrived by time t.
  bool receive(double t, uint8_t& byte);
  [[nodiscard]] std::size_t in_flight() const { return queue_.size(); }
  void set_config(const LinkConfig& cfg) { cfg_ = cfg; }

 private:
  struct InFlight {
    double arrival;
    uint8_t byte;
  };
  LinkConfig cfg_;
  std::mt19937_64 rng_;
  double line_free_ = 0;  ///< when the sender's UART finishes the previous byte
  double last_arrival_ = 0;
  std::deque<InFlight> queue_;
};

}  // namespace mecanum::sim
