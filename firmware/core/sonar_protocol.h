#pragma once
// The frames of the kit's "Dual UltraSonic" sensors on the RS485 bus (Nexus
// Robot kit manual, "Communication Protocols"; docs/protocol.md, "Sonar bus"):
//
//   0x55 0xAA  address  length  command  data[length]  sum
//
// sum = the low byte of the sum of every byte before it (headers included).
// 19200 baud 8N1, half duplex: the master (the firmware) talks, a slave answers.
// Commands: setAddr (0x55, data: the new address; every sensor on the bus
// takes it), trigger (0x01, no data, no answer: one measurement, ready after
// 30 ms), getDist (0x02, no data; answer data: distance in cm, high byte
// first, 0xFFFF = no echo). Pure functions and a byte-wise decoder, no I/O:
// the firmware's driver and the simulator's bus slaves share them.

#include <stdint.h>

namespace mecanum_fw {

static const uint8_t kSonarHeader0 = 0x55, kSonarHeader1 = 0xAA;
static const uint8_t kSonarTrigger = 0x01, kSonarGetDist = 0x02, kSonarSetAddr = 0x55;
static const uint32_t kSonarBaud = 19200;
static const uint8_t kSonarCount = 4;            ///< sensors on the kit's bus
static const uint8_t kSonarFirstAddress = 0x11;  ///< sensor i answers to 0x11 + i
static const uint16_t kSonarNoEcho = 0xFFFF;     ///< getDist: nothing within range
static const uint8_t kSonarMaxData = 2;          ///< data bytes of any frame used here
static const uint8_t kSonarMaxFrame = 6 + kSonarMaxData;
/// A measurement is ready this long after its trigger frame (the manual's 30 ms).
static const uint8_t kSonarMeasureMs = 30;

/// Low byte of the sum of n bytes.
uint8_t sonar_checksum(const uint8_t* p, uint8_t n);

/// Writes the frame (address, command, `len` <= kSonarMaxData data bytes) into
/// buf (kSonarMaxFrame bytes); returns its length (6 + len), 0 if len is too large.
uint8_t sonar_encode(uint8_t* buf, uint8_t address, uint8_t command, const uint8_t* data,
                     uint8_t len);

/// One decoded frame.
struct SonarFrame {
  uint8_t address, command, length;
  uint8_t data[kSonarMaxData];
  /// The two data bytes as a big-endian number (getDist's distance in cm).
  uint16_t word() const { return static_cast<uint16_t>(data[0] << 8 | data[1]); }
};

/// Reassembles frames from a byte stream, one byte at a time, bounded work per
/// byte. Noise, a wrong checksum or a length beyond kSonarMaxData drop the
/// partial frame; the decoder then hunts for the next header.
class SonarDecoder {
 public:
  void reset() { have_ = 0; }
  /// Feeds one byte; true when it completed a valid frame (then in `out`).
  bool feed(uint8_t byte, SonarFrame& out);

 private:
  uint8_t buf_[kSonarMaxFrame];
  uint8_t have_;  ///< bytes of the current frame so far
};

}  // namespace mecanum_fw
