// The sonar bus at the AVR's pins (sim/sonar_pin_bus) without simavr: a master that
// drives D6/D13 as the firmware's software UART does (19231 baud, its own bit timing here),
// and the sensors' answer read back from the levels the bus drives, with this test's own
// 8N1 decoder. The whole chain with the real binary is test_pil (PilSonar*) and
// test_firmware_simavr (FwSimavrSonar*).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include "sim/sonar_pin_bus.hpp"
#include "sonar_protocol.h"

using namespace mecanum::sim;

namespace {

constexpr double kMasterBit = 52e-6;  // the firmware's bit: 13 counts of 4 us (19231 baud)

/// Runs the bus with a master that drives the given D6 levels while D13 is high, delivering
/// pin changes and the bus's wake-ups in time order; records what the bus drives on D6.
struct Rig final : AvrPinDriver {
  SonarPinBus bus;
  std::vector<std::pair<double, bool>> driven;  ///< (t, level) the bus put on D6
  double now = 0;
  void drive(AvrPin pin, bool level) override {
    EXPECT_EQ(pin.port, 'D');
    EXPECT_EQ(pin.bit, 6);
    driven.emplace_back(now, level);
    // simavr reports the pin's change back to watchers: the bus must not take it for the AVR's.
    bus.on_pin(pin, level, now, *this);
  }
  /// The master's changes: (t, pin, level).
  struct Change {
    double t;
    AvrPin pin;
    bool level;
  };
  void run(std::vector<Change> changes, double until) {
    std::sort(changes.begin(), changes.end(),
              [](const Change& a, const Change& b) { return a.t < b.t; });
    std::size_t k = 0;
    for (int guard = 0; guard < 100000; ++guard) {
      const double pin_t = k < changes.size() ? changes[k].t : until;
      const double event_t = bus.next_event();
      if (std::min(pin_t, event_t) >= until) return;
      if (event_t <= pin_t) {
        now = event_t;
        bus.on_event(now, *this);
      } else {
        now = pin_t;
        bus.on_pin(changes[k].pin, changes[k].level, now, *this);
        ++k;
      }
    }
    ADD_FAILURE() << "the bus did not settle";
  }
};

/// The master sends `bytes` from t0 (D13 high before, low after), 8N1 at the firmware's bit.
std::vector<Rig::Change> master_frame(const std::vector<uint8_t>& bytes, double t0,
                                      bool stop_bits = true) {
  std::vector<Rig::Change> c;
  c.push_back({t0 - 10e-6, SonarPinBus::kData, true});
  c.push_back({t0 - 8e-6, SonarPinBus::kDirection, true});
  double t = t0;
  for (uint8_t b : bytes) {
    c.push_back({t, SonarPinBus::kData, false});  // start bit
    for (int j = 0; j < 8; ++j)
      c.push_back({t + (1 + j) * kMasterBit, SonarPinBus::kData, ((b >> j) & 1) != 0});
    c.push_back({t + 9 * kMasterBit, SonarPinBus::kData, stop_bits});
    t += 10 * kMasterBit;
  }
  c.push_back({t + 1e-6, SonarPinBus::kData, true});
  c.push_back({t + 2e-6, SonarPinBus::kDirection, false});
  return c;
}

std::vector<uint8_t> frame(uint8_t address, uint8_t command) {
  uint8_t buf[mecanum_fw::kSonarMaxFrame];
  const uint8_t n = mecanum_fw::sonar_encode(buf, address, command, nullptr, 0);
  return {buf, buf + n};
}

/// This test's own 8N1 reader of the levels the bus drove (19200 baud, middle of each bit).
std::vector<uint8_t> read_driven(const std::vector<std::pair<double, bool>>& levels) {
  const double bit = 1.0 / 19200;
  auto level_at = [&](double t) {
    bool v = true;
    for (const auto& [when, l] : levels) {
      if (when > t) break;
      v = l;
    }
    return v;
  };
  std::vector<uint8_t> out;
  for (std::size_t i = 1; i < levels.size(); ++i) {
    if (levels[i].second || !levels[i - 1].second) continue;  // a falling edge: a start bit
    const double s = levels[i].first;
    int b = 0;
    for (int k = 0; k < 8; ++k) b |= (level_at(s + (1.5 + k) * bit) ? 1 : 0) << k;
    EXPECT_TRUE(level_at(s + 9.5 * bit)) << "stop bit";
    out.push_back(static_cast<uint8_t>(b));
    while (i + 1 < levels.size() && levels[i + 1].first < s + 9.5 * bit) ++i;
  }
  return out;
}

}  // namespace

TEST(SonarPinBus, AnswersTheFirmwaresFramesBitByBit) {
  Rig rig;
  std::vector<std::pair<double, uint8_t>> heard;  // (t, command)
  rig.bus.set_listener(
      [&](const mecanum_fw::SonarFrame& f, double t) { heard.emplace_back(t, f.command); });
  rig.bus.set_echo([](uint8_t address, double) -> std::optional<double> {
    if (address == 0x12) return 1234.0;  // mm: 123 cm on the wire
    return std::numeric_limits<double>::quiet_NaN();
  });
  auto changes = master_frame(frame(0x12, mecanum_fw::kSonarTrigger), 0.001);
  const auto ask = master_frame(frame(0x12, mecanum_fw::kSonarGetDist), 0.040);
  changes.insert(changes.end(), ask.begin(), ask.end());
  rig.run(changes, 0.080);
  EXPECT_EQ(rig.bus.framing_errors(), 0);
  ASSERT_EQ(heard.size(), 2u);
  EXPECT_EQ(heard[0].second, mecanum_fw::kSonarTrigger);
  EXPECT_EQ(heard[1].second, mecanum_fw::kSonarGetDist);
  // Heard when the frame's last stop bit is over (at the sensors' 19200 baud: 0.16 % slower).
  const double trigger_end = 0.001 + frame(0x12, 1).size() * 10 * kMasterBit;
  EXPECT_NEAR(heard[0].first, trigger_end, 2 * kMasterBit);
  // The answer: driven only after the getDist frame, and it decodes to 123 cm from 0x12.
  std::vector<std::pair<double, bool>> answer{{0.040, true}};  // the idle level before it
  for (const auto& d : rig.driven)
    if (d.first > 0.040) answer.push_back(d);
  ASSERT_GT(answer.size(), 1u);
  EXPECT_GT(answer[1].first, heard[1].first);
  mecanum_fw::SonarDecoder decoder{};
  decoder.reset();
  mecanum_fw::SonarFrame f{};
  bool got = false;
  for (uint8_t b : read_driven(answer)) got = decoder.feed(b, f) || got;
  ASSERT_TRUE(got);
  EXPECT_EQ(f.address, 0x12);
  EXPECT_EQ(f.command, mecanum_fw::kSonarGetDist);
  EXPECT_EQ(f.word(), 123);
  // The bus idles high: the last level it drove is 1.
  EXPECT_TRUE(rig.driven.back().second);
}

TEST(SonarPinBus, AByteWithoutItsStopBitIsAFramingErrorAndNoFrame) {
  Rig rig;
  int frames = 0;
  rig.bus.set_listener([&](const mecanum_fw::SonarFrame&, double) { ++frames; });
  rig.bus.set_echo([](uint8_t, double) -> std::optional<double> { return 500.0; });
  rig.run(master_frame(frame(0x11, mecanum_fw::kSonarTrigger), 0.001, false), 0.05);
  EXPECT_GT(rig.bus.framing_errors(), 0);
  EXPECT_EQ(frames, 0);
  // Nothing answered: the bus only put its idle level on the wire.
  ASSERT_EQ(rig.driven.size(), 1u);
  EXPECT_TRUE(rig.driven[0].second);
}
