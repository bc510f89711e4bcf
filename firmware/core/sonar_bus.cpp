#include "sonar_bus.h"

namespace mecanum_fw {

void SonarBus::begin(uint32_t now_ms) {
  for (uint8_t i = 0; i < kSonarCount; ++i) {
    Sensor& s = sensors_[i];
    s.taken_ms = s.probed_ms = now_ms;
    s.range_mm = 0;
    s.misses = 0;
    s.valid = s.dead = false;  // pinged at once; dead only after kDeadAfterMisses misses
  }
  decoder_.reset();
  ping_ms_ = asked_ms_ = now_ms;
  pings_ = 0;
  phase_ = kIdle;
  current_ = next_ = 0;
  pinged_ = false;
}

bool SonarBus::choose(uint32_t now_ms) {
  for (uint8_t k = 0; k < kSonarCount; ++k) {
    const uint8_t i = static_cast<uint8_t>((next_ + k) % kSonarCount);
    const Sensor& s = sensors_[i];
    if (!s.dead || static_cast<uint32_t>(now_ms - s.probed_ms) >= kReprobeMs) {
      current_ = i;
      next_ = static_cast<uint8_t>((i + 1) % kSonarCount);
      return true;
    }
  }
  return false;
}

void SonarBus::poll(uint32_t now_ms, SonarPort& port) {
  uint8_t byte;
  if (phase_ != kAwaiting) {
    // Nobody should talk now: whatever arrives is noise (or a late answer); drop it.
    for (uint8_t n = 0; n < kMaxBytesPerPoll && port.read(byte); ++n) {
    }
  }
  switch (phase_) {
    case kIdle: {
      if (pinged_ && static_cast<uint32_t>(now_ms - ping_ms_) < kPingGapMs) return;
      if (!choose(now_ms)) return;
      uint8_t frame[kSonarMaxFrame];
      const uint8_t n = sonar_encode(frame, static_cast<uint8_t>(kSonarFirstAddress + current_),
                                     kSonarTrigger, 0, 0);
      if (!port.send(frame, n)) {
        next_ = current_;  // the port is busy: the same sensor next time
        return;
      }
      ping_ms_ = now_ms;
      pinged_ = true;
      sensors_[current_].probed_ms = now_ms;
      ++pings_;
      phase_ = kMeasuring;
      return;
    }
    case kMeasuring: {
      if (static_cast<uint32_t>(now_ms - ping_ms_) < kAskAfterMs) return;
      uint8_t frame[kSonarMaxFrame];
      const uint8_t n = sonar_encode(frame, static_cast<uint8_t>(kSonarFirstAddress + current_),
                                     kSonarGetDist, 0, 0);
      if (!port.send(frame, n)) return;
      decoder_.reset();
      asked_ms_ = now_ms;
      phase_ = kAwaiting;
      return;
    }
    case kAwaiting: {
      SonarFrame f;
      for (uint8_t n = 0; n < kMaxBytesPerPoll && port.read(byte); ++n) {
        // Only the asked sensor's distance answer counts; our own getDist
        // (length 0), other addresses and damaged frames are ignored.
        if (decoder_.feed(byte, f) && f.command == kSonarGetDist && f.length == 2 &&
            f.address == kSonarFirstAddress + current_) {
          store(f.word());
          phase_ = kIdle;
          return;
        }
      }
      if (static_cast<uint32_t>(now_ms - asked_ms_) >= kReplyTimeoutMs) {
        miss();
        phase_ = kIdle;
      }
      return;
    }
  }
}

void SonarBus::store(uint16_t cm) {
  Sensor& s = sensors_[current_];
  s.taken_ms = ping_ms_;  // the echo was measured at the trigger
  s.range_mm = cm == kSonarNoEcho || cm >= kMaxCm ? 0 : static_cast<int16_t>(cm * 10);
  s.valid = true;
  s.dead = false;
  s.misses = 0;
}

void SonarBus::miss() {
  Sensor& s = sensors_[current_];
  if (s.misses < kDeadAfterMisses) ++s.misses;
  if (s.misses >= kDeadAfterMisses) s.dead = true;
}

int16_t SonarBus::range_mm(uint8_t i) const {
  const Sensor& s = sensors_[i];
  return s.dead || !s.valid ? kDead : s.range_mm;
}

uint16_t SonarBus::age_ms(uint8_t i, uint32_t now_ms) const {
  const Sensor& s = sensors_[i];
  if (!s.valid) return kAgeMax;
  const uint32_t age = now_ms - s.taken_ms;
  return age >= kAgeMax ? kAgeMax : static_cast<uint16_t>(age);
}

}  // namespace mecanum_fw
