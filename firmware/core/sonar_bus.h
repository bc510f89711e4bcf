#pragma once
// The master of the sonar bus (firmware/core/sonar_protocol.h): pings the
// kit's four sensors in turn and keeps each one's newest range and its time.
// Never waits: poll() is called from the main loop with the time and a byte
// port, does a bounded amount of work and returns.
//
//   idle --(>= kPingGapMs since the last ping)--> trigger sensor i
//   measuring --(kAskAfterMs after the trigger)--> getDist
//   awaiting --(its valid answer)--> reading stored, next sensor
//             --(kReplyTimeoutMs without one)--> a miss; kDeadAfterMisses
//               misses in a row: dead (reported -1, skipped by the round
//               robin, re-probed every kReprobeMs)
//
// Why these times: an echo can travel 3 m and back in 18 ms, so 35 ms between
// pings keeps one sensor from hearing another's ping (cross-talk); the sensor
// needs 30 ms after a trigger (the manual), plus 2.6 ms for the trigger frame
// itself at 19200 baud; its answer takes 4.2 ms on the wire. A round of four
// sensors therefore takes about 180 ms.

#include <stdint.h>

#include "sonar_protocol.h"

namespace mecanum_fw {

/// The bus as the driver sees it (a software UART on the AVR, the simulated
/// slaves in the simulator, a script in tests).
class SonarPort {
 public:
  /// Starts sending a whole frame (the port then drives the bus, and listens
  /// again after the last byte); false, with nothing sent, while it is still busy.
  virtual bool send(const uint8_t* bytes, uint8_t n) = 0;
  /// The next received byte; false when none is waiting.
  virtual bool read(uint8_t& byte) = 0;

 protected:
  ~SonarPort() = default;
};

class SonarBus {
 public:
  static const uint8_t kPingGapMs = 35;   ///< at least this between two triggers
  static const uint8_t kAskAfterMs = 36;  ///< trigger -> getDist (2.6 ms frame + 30 ms + margin)
  static const uint8_t kReplyTimeoutMs = 20;  ///< getDist -> answer (frames 6.8 ms + processing)
  static const uint8_t kDeadAfterMisses = 3;
  static const uint16_t kReprobeMs = 2000;     ///< a dead sensor is pinged again this often
  static const uint8_t kMaxBytesPerPoll = 16;  ///< bounded work per poll
  static const int16_t kDead = -1;
  static const uint16_t kAgeMax = 65535;
  /// Readings from kMaxCm on are no trusted echo (the sensor reaches 3 m): "no echo".
  static const uint16_t kMaxCm = 1000;

  void begin(uint32_t now_ms);
  /// One step of the state machine (see above).
  void poll(uint32_t now_ms, SonarPort& port);

  /// Sensor i's newest range in mm: kDead (-1) while dead or before its first
  /// answer, 0 for no echo, else 10..9990 (the sensor measures whole cm).
  int16_t range_mm(uint8_t i) const;
  /// ms since sensor i's newest reading was taken (at its trigger), saturating
  /// at kAgeMax; kAgeMax when it never answered.
  uint16_t age_ms(uint8_t i, uint32_t now_ms) const;
  bool dead(uint8_t i) const { return sensors_[i].misses >= kDeadAfterMisses; }
  /// Triggers sent since begin() (for tests and the simavr harness).
  uint16_t pings() const { return pings_; }

 private:
  // Compact on purpose (flash): 16-bit times for the bus's own intervals
  // (all < 65 s), 32 bit only for a reading's age; the answer is matched
  // against the one frame expected, byte by byte, instead of a general decoder.
  enum Phase : uint8_t { kIdle, kMeasuring, kAwaiting };
  struct Sensor {
    uint32_t taken_ms;   ///< trigger time of the newest reading
    uint16_t probed_ms;  ///< last trigger (for re-probing a dead sensor)
    int16_t range_mm;    ///< newest reading (0 = no echo); valid when `valid`
    uint8_t misses;      ///< unanswered getDist in a row (kDeadAfterMisses: dead)
    bool valid;
  };

  /// Sends the command to the current sensor; false while the port is busy.
  bool command(SonarPort& port, uint8_t cmd);

  Sensor sensors_[kSonarCount];
  uint32_t ping_ms_;   ///< the current cycle's trigger
  uint16_t asked_ms_;  ///< its getDist
  uint16_t pings_;
  uint16_t sum_;     ///< running sum of the answer so far
  uint8_t matched_;  ///< bytes of the expected answer seen so far
  uint16_t dist_;    ///< the answer's distance (cm) so far
  Phase phase_;
  uint8_t current_;
  bool pinged_;  ///< any trigger sent yet (ping_ms_ valid)
};

}  // namespace mecanum_fw
