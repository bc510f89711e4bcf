#include "sonar_protocol.h"

namespace mecanum_fw {

uint8_t sonar_checksum(const uint8_t* p, uint8_t n) {
  uint8_t sum = 0;
  for (uint8_t i = 0; i < n; ++i) sum = static_cast<uint8_t>(sum + p[i]);
  return sum;
}

uint8_t sonar_encode(uint8_t* buf, uint8_t address, uint8_t command, const uint8_t* data,
                     uint8_t len) {
  if (len > kSonarMaxData) return 0;
  buf[0] = kSonarHeader0;
  buf[1] = kSonarHeader1;
  buf[2] = address;
  buf[3] = len;
  buf[4] = command;
  for (uint8_t i = 0; i < len; ++i) buf[5 + i] = data[i];
  buf[5 + len] = sonar_checksum(buf, static_cast<uint8_t>(5 + len));
  return static_cast<uint8_t>(6 + len);
}

bool SonarDecoder::feed(uint8_t byte, SonarFrame& out) {
  // Positions: 0, 1 header; 2 address; 3 length; 4 command; data; sum.
  if (have_ == 0) {
    if (byte == kSonarHeader0) buf_[have_++] = byte;
    return false;
  }
  if (have_ == 1) {
    if (byte == kSonarHeader1)
      buf_[have_++] = byte;
    else if (byte != kSonarHeader0)  // 0x55 0x55 0xAA: the second 0x55 may start the frame
      have_ = 0;
    return false;
  }
  if (have_ == 3 && byte > kSonarMaxData) {  // no frame of ours is that long: noise
    have_ = byte == kSonarHeader0 ? 1 : 0;
    return false;
  }
  buf_[have_++] = byte;
  if (have_ < 6 || have_ < 6 + buf_[3]) return false;
  const uint8_t n = have_;
  have_ = 0;
  if (sonar_checksum(buf_, static_cast<uint8_t>(n - 1)) != buf_[n - 1]) return false;
  out.address = buf_[2];
  out.length = buf_[3];
  out.command = buf_[4];
  out.data[0] = out.data[1] = 0;
  for (uint8_t i = 0; i < out.length; ++i) out.data[i] = buf_[5 + i];
  return true;
}

}  // namespace mecanum_fw
