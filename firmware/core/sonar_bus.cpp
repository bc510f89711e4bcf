#include "sonar_bus.h"

#include <string.h>

namespace mecanum_fw {

void SonarBus::begin(uint32_t now_ms) {
  // All zero (no reading, no misses: pinged at once, dead only after
  // kDeadAfterMisses misses; idle), then the clocks.
  static_assert(__is_trivially_copyable(SonarBus), "begin() zero-fills the bus");
  memset(static_cast<void*>(this), 0, sizeof *this);
  for (uint8_t i = 0; i < kSonarCount; ++i) {
    sensors_[i].taken_ms = now_ms;
    sensors_[i].probed_ms = static_cast<uint16_t>(now_ms);
  }
  ping_ms_ = now_ms;
  asked_ms_ = static_cast<uint16_t>(now_ms);
  current_ = kSonarCount - 1;  // the round robin starts at sensor 0
}

bool SonarBus::command(SonarPort& port, uint8_t cmd) {
  uint8_t frame[kSonarMaxFrame];
  const uint8_t n =
      sonar_encode(frame, static_cast<uint8_t>(kSonarFirstAddress + current_), cmd, 0, 0);
  return port.send(frame, n);
}

void SonarBus::poll(uint32_t now_ms, SonarPort& port) {
  const uint16_t now = static_cast<uint16_t>(now_ms);
  uint8_t byte;
  if (phase_ == kIdle) {
    if (pinged_ && now_ms - ping_ms_ < kPingGapMs) return;
    // Round robin: the next sensor that is alive, or dead with its re-probe due.
    uint8_t next = current_;
    for (uint8_t k = 0; k < kSonarCount; ++k) {
      next = static_cast<uint8_t>((next + 1) & (kSonarCount - 1));
      const Sensor& s = sensors_[next];
      if (s.misses < kDeadAfterMisses || static_cast<uint16_t>(now - s.probed_ms) >= kReprobeMs)
        break;
      if (k == kSonarCount - 1) return;  // all dead, none due
    }
    const uint8_t previous = current_;
    current_ = next;
    if (!command(port, kSonarTrigger)) {
      current_ = previous;  // the port is busy: the same choice next time
      return;
    }
    ping_ms_ = now_ms;
    pinged_ = true;
    sensors_[current_].probed_ms = now;
    ++pings_;
    phase_ = kMeasuring;
    return;
  }
  if (phase_ == kMeasuring) {
    // Nobody should talk now: whatever arrives is noise (or a late answer); drop it.
    for (uint8_t n = 0; n < kMaxBytesPerPoll && port.read(byte); ++n) {
    }
    if (now_ms - ping_ms_ < kAskAfterMs || !command(port, kSonarGetDist)) return;
    asked_ms_ = now;
    matched_ = 0;
    phase_ = kAwaiting;
    return;
  }
  // Awaiting the answer 55 AA address 02 02 H L sum from the asked sensor;
  // anything else (our own getDist, other addresses, damaged frames) is skipped.
  Sensor& s = sensors_[current_];
  for (uint8_t n = 0; n < kMaxBytesPerPoll && port.read(byte); ++n) {
    const uint8_t i = matched_;
    uint8_t expected = kSonarGetDist;  // positions 3 (length 2) and 4 (command 2)
    if (i == 0) expected = kSonarHeader0;
    if (i == 1) expected = kSonarHeader1;
    if (i == 2) expected = static_cast<uint8_t>(kSonarFirstAddress + current_);
    if (i < 5 && byte != expected) {  // resynchronise: this byte may start a frame
      matched_ = byte == kSonarHeader0 ? 1 : 0;
      sum_ = byte;
      continue;
    }
    if (i == 0) sum_ = 0;
    if (i == 5) dist_ = static_cast<uint16_t>(byte << 8);
    if (i == 6) dist_ = static_cast<uint16_t>(dist_ | byte);
    if (i < 7) {
      sum_ = static_cast<uint16_t>(sum_ + byte);
      matched_ = static_cast<uint8_t>(i + 1);
      continue;
    }
    matched_ = 0;
    if (static_cast<uint8_t>(sum_) != byte) continue;  // damaged: a miss unless a good one follows
    // 0xFFFF (no echo) and anything from kMaxCm on: no trusted echo.
    s.range_mm = dist_ >= kMaxCm ? 0 : static_cast<int16_t>(dist_ * 10);
    s.taken_ms = ping_ms_;  // the echo was measured at the trigger
    s.valid = true;
    s.misses = 0;
    phase_ = kIdle;
    return;
  }
  if (static_cast<uint16_t>(now - asked_ms_) >= kReplyTimeoutMs) {
    if (s.misses < kDeadAfterMisses) ++s.misses;
    phase_ = kIdle;
  }
}

int16_t SonarBus::range_mm(uint8_t i) const {
  const Sensor& s = sensors_[i];
  return s.misses >= kDeadAfterMisses || !s.valid ? kDead : s.range_mm;
}

uint16_t SonarBus::age_ms(uint8_t i, uint32_t now_ms) const {
  const Sensor& s = sensors_[i];
  const uint32_t age = now_ms - s.taken_ms;
  return !s.valid || age >= kAgeMax ? kAgeMax : static_cast<uint16_t>(age);
}

}  // namespace mecanum_fw
