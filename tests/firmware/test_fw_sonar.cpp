// The sonar bus master (firmware/core/sonar_bus.h) against scripted bus slaves,
// and the frames (sonar_protocol.h) against the kit manual's own examples.
#include <gtest/gtest.h>

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "sonar_bus.h"
#include "sonar_protocol.h"
#include "vehicle_core.h"

using namespace mecanum_fw;

namespace {

using Bytes = std::vector<uint8_t>;

/// A reply frame built by hand (not by sonar_encode): header, address, 2, getDist, H, L, sum.
Bytes dist_reply(uint8_t address, uint16_t cm) {
  Bytes f = {0x55,
             0xAA,
             address,
             0x02,
             0x02,
             static_cast<uint8_t>(cm >> 8),
             static_cast<uint8_t>(cm & 0xFF)};
  unsigned sum = 0;
  for (uint8_t b : f) sum += b;
  f.push_back(static_cast<uint8_t>(sum & 0xFF));
  return f;
}

struct Sent {
  uint32_t t;
  Bytes bytes;
};

/// The bus with four scripted slaves. Each answers getDist `latency_ms` after
/// it was asked, with its `cm` (or not at all while `silent`); `mangle` may
/// damage the answer on its way.
struct ScriptBus : SonarPort {
  uint32_t now = 0;
  std::vector<Sent> sent;
  std::deque<std::pair<uint32_t, uint8_t>> wire;  // bytes to the master, with arrival time
  std::map<uint8_t, uint16_t> cm = {{0x11, 50}, {0x12, 120}, {0x13, 0xFFFF}, {0x14, 299}};
  std::map<uint8_t, bool> silent;
  uint32_t latency_ms = 5;
  std::function<void(uint8_t address, Bytes&)> mangle;
  int reads = 0;

  bool send(const uint8_t* p, uint8_t n) override {
    sent.push_back({now, Bytes(p, p + n)});
    const Bytes& f = sent.back().bytes;
    if (f.size() == 6 && f[4] == 0x02 && !silent[f[2]]) {
      Bytes r = dist_reply(f[2], cm[f[2]]);
      if (mangle) mangle(f[2], r);
      for (uint8_t b : r) wire.emplace_back(now + latency_ms, b);
    }
    return true;
  }
  bool read(uint8_t& b) override {
    if (wire.empty() || wire.front().first > now) return false;
    b = wire.front().second;
    wire.pop_front();
    ++reads;
    return true;
  }
  /// Runs the master for `ms` milliseconds, polled every millisecond.
  void run(SonarBus& bus, uint32_t ms) {
    for (uint32_t k = 0; k < ms; ++k, ++now) bus.poll(now, *this);
  }
  std::vector<Sent> triggers(int address = -1) const {
    std::vector<Sent> out;
    for (const Sent& s : sent)
      if (s.bytes[4] == 0x01 && (address < 0 || s.bytes[2] == address)) out.push_back(s);
    return out;
  }
};

}  // namespace

TEST(FwSonarProtocol, CommandFramesMatchTheKitManual) {
  uint8_t buf[kSonarMaxFrame];
  // The manual's getDist example for address 0x11: 0x55 0xaa 0x11 0x00 0x02 0x12.
  ASSERT_EQ(sonar_encode(buf, 0x11, kSonarGetDist, nullptr, 0), 6);
  EXPECT_EQ(Bytes(buf, buf + 6), (Bytes{0x55, 0xAA, 0x11, 0x00, 0x02, 0x12}));
  // Its read-temperature example (command 3) follows the same sum: 0x13.
  ASSERT_EQ(sonar_encode(buf, 0x11, 0x03, nullptr, 0), 6);
  EXPECT_EQ(buf[5], 0x13);
  ASSERT_EQ(sonar_encode(buf, 0x14, kSonarTrigger, nullptr, 0), 6);
  EXPECT_EQ(Bytes(buf, buf + 6), (Bytes{0x55, 0xAA, 0x14, 0x00, 0x01, 0x14}));
  const uint8_t to12 = 0x12;
  ASSERT_EQ(sonar_encode(buf, 0x11, kSonarSetAddr, &to12, 1), 7);
  EXPECT_EQ(Bytes(buf, buf + 7), (Bytes{0x55, 0xAA, 0x11, 0x01, 0x55, 0x12, 0x78}));
  const uint8_t three[3] = {1, 2, 3};
  EXPECT_EQ(sonar_encode(buf, 0x11, 0x09, three, 3), 0);  // longer than any frame of ours
}

TEST(FwSonarProtocol, DecoderTakesValidFramesAndDropsDamagedOnes) {
  SonarDecoder d;
  d.reset();
  SonarFrame f{};
  auto feed = [&](const Bytes& bytes) {
    int frames = 0;
    for (uint8_t b : bytes) frames += d.feed(b, f) ? 1 : 0;
    return frames;
  };
  EXPECT_EQ(feed(dist_reply(0x11, 266)), 1);  // the manual's "266 cm"
  EXPECT_EQ(f.address, 0x11);
  EXPECT_EQ(f.command, 0x02);
  EXPECT_EQ(f.length, 2);
  EXPECT_EQ(f.word(), 266);
  Bytes bad = dist_reply(0x12, 100);
  bad.back() ^= 0x01;
  EXPECT_EQ(feed(bad), 0);  // wrong sum
  // Noise, a stray header byte, a repeated 0x55, then a good frame: found.
  Bytes noisy = {0x00, 0xFF, 0x55, 0x13, 0x55, 0x55};
  const Bytes good = dist_reply(0x13, 42);
  noisy.insert(noisy.end(), good.begin() + 1, good.end());  // 0x55 0x55 0xAA ...
  EXPECT_EQ(feed(noisy), 1);
  EXPECT_EQ(f.address, 0x13);
  EXPECT_EQ(f.word(), 42);
  // A length beyond two data bytes is noise; the decoder hunts on.
  EXPECT_EQ(feed(Bytes{0x55, 0xAA, 0x11, 0x09, 0x02}), 0);
  EXPECT_EQ(feed(dist_reply(0x14, 7)), 1);
  EXPECT_EQ(f.word(), 7);
  // The master's own getDist (length 0) is a valid frame, but no distance.
  EXPECT_EQ(feed(Bytes{0x55, 0xAA, 0x11, 0x00, 0x02, 0x12}), 1);
  EXPECT_EQ(f.length, 0);
}

TEST(FwSonarBus, RoundRobinWithTheKitsTiming) {
  ScriptBus bus;
  SonarBus master;
  master.begin(0);
  bus.run(master, 2000);
  const auto trig = bus.triggers();
  ASSERT_GE(trig.size(), 40u);  // about 44 ms per sensor
  for (std::size_t k = 0; k < trig.size(); ++k) {
    EXPECT_EQ(trig[k].bytes[2], 0x11 + k % 4) << k;
    if (k) {
      EXPECT_GE(trig[k].t - trig[k - 1].t, 35u) << k;
    }
  }
  // getDist follows each trigger after the sensor's 30 ms plus the trigger frame (2.6 ms).
  for (std::size_t k = 0; k + 1 < bus.sent.size(); ++k) {
    if (bus.sent[k].bytes[4] != 0x01) continue;
    ASSERT_EQ(bus.sent[k + 1].bytes[4], 0x02);
    EXPECT_EQ(bus.sent[k + 1].bytes[2], bus.sent[k].bytes[2]);
    EXPECT_GE(bus.sent[k + 1].t - bus.sent[k].t, 33u);
  }
  EXPECT_EQ(master.range_mm(0), 500);
  EXPECT_EQ(master.range_mm(1), 1200);
  EXPECT_EQ(master.range_mm(2), 0);  // 0xFFFF: no echo
  EXPECT_EQ(master.range_mm(3), 2990);
  for (uint8_t i = 0; i < 4; ++i) {
    EXPECT_FALSE(master.dead(i));
    // A reading is at most one round (4 sensors, <= 45 ms each) plus its own cycle old.
    EXPECT_LE(master.age_ms(i, bus.now), 4 * 45 + 45) << int(i);
  }
  EXPECT_EQ(master.pings(), trig.size());
}

TEST(FwSonarBus, AgeIsCountedFromTheTriggerAndSaturates) {
  ScriptBus bus;
  SonarBus master;
  master.begin(0);
  for (uint8_t i = 0; i < 4; ++i) EXPECT_EQ(master.age_ms(i, 0), 65535);
  for (uint8_t i = 0; i < 4; ++i) EXPECT_EQ(master.range_mm(i), -1);  // never answered yet
  bus.run(master, 60);  // the first sensor answered: triggered at 0
  EXPECT_EQ(master.range_mm(0), 500);
  EXPECT_EQ(master.age_ms(0, bus.now), bus.now);
  EXPECT_EQ(master.age_ms(0, 70000), 65535);
}

TEST(FwSonarBus, ASilentSensorTurnsDeadIsSkippedAndRecovers) {
  ScriptBus bus;
  SonarBus master;
  master.begin(0);
  bus.run(master, 1000);
  ASSERT_EQ(master.range_mm(2), 0);
  bus.silent[0x13] = true;
  const uint32_t died = bus.now;
  bus.run(master, 1000);
  EXPECT_TRUE(master.dead(2));
  EXPECT_EQ(master.range_mm(2), -1);
  // Age since the last good reading, still counting.
  EXPECT_GE(master.age_ms(2, bus.now), bus.now - died);
  // Skipped: over the next 10 s only a re-probe every 2 s; the others keep their rate.
  const std::size_t before = bus.triggers(0x13).size(), others = bus.triggers(0x11).size();
  bus.run(master, 10000);
  const std::size_t probes = bus.triggers(0x13).size() - before;
  EXPECT_GE(probes, 4u);
  EXPECT_LE(probes, 6u);
  const std::size_t pings11 = bus.triggers(0x11).size() - others;
  EXPECT_GE(pings11,
            10000u / (3 * 45 + 60));  // a round of three live ones plus a probe now and then
  for (uint8_t i : {0, 1, 3}) EXPECT_FALSE(master.dead(i));
  // Back: answered at its next re-probe (<= 2 s + one round).
  bus.silent[0x13] = false;
  bus.cm[0x13] = 80;
  bus.run(master, 2300);
  EXPECT_FALSE(master.dead(2));
  EXPECT_EQ(master.range_mm(2), 800);
}

TEST(FwSonarBus, OneMissIsNotDeath) {
  ScriptBus bus;
  SonarBus master;
  master.begin(0);
  bus.run(master, 500);
  bool drop_next = true;
  bus.mangle = [&](uint8_t address, Bytes& r) {
    if (address == 0x12 && drop_next) r.clear(), drop_next = false;
  };
  bus.run(master, 1000);
  EXPECT_FALSE(master.dead(1));
  EXPECT_EQ(master.range_mm(1), 1200);
}

TEST(FwSonarBus, DamagedOrForeignAnswersAreIgnored) {
  for (int kind = 0; kind < 3; ++kind) {
    ScriptBus bus;
    SonarBus master;
    master.begin(0);
    bus.mangle = [&](uint8_t address, Bytes& r) {
      if (address != 0x12) return;
      if (kind == 0) r.back() ^= 0x40;         // bad sum
      if (kind == 1) r = dist_reply(0x13, 7);  // another sensor's answer
      if (kind == 2) r[4] = 0x03, r.back() = static_cast<uint8_t>(r.back() + 1);  // temperature
    };
    bus.run(master, 1500);
    EXPECT_EQ(master.range_mm(1), -1) << kind;  // never a reading from it
    EXPECT_TRUE(master.dead(1)) << kind;
    EXPECT_EQ(master.range_mm(2), 0)
        << kind;  // and 0x13's own range not disturbed by the stray one
  }
}

TEST(FwSonarBus, NoiseBeforeAValidAnswerIsSkipped) {
  ScriptBus bus;
  SonarBus master;
  master.begin(0);
  bus.mangle = [&](uint8_t, Bytes& r) { r.insert(r.begin(), {0x00, 0x55, 0x12, 0xFF}); };
  bus.run(master, 1000);
  for (uint8_t i = 0; i < 4; ++i) EXPECT_FALSE(master.dead(i));
  EXPECT_EQ(master.range_mm(3), 2990);
}

TEST(FwSonarBus, ImplausibleRangesAreNoEcho) {
  ScriptBus bus;
  bus.cm[0x11] = 1000;  // 10 m: beyond the kit's 3 m by far
  bus.cm[0x12] = 999;
  SonarBus master;
  master.begin(0);
  bus.run(master, 1000);
  EXPECT_EQ(master.range_mm(0), 0);
  EXPECT_EQ(master.range_mm(1), 9990);
}

TEST(FwSonarBus, WorkPerPollIsBoundedUnderAFlood) {
  ScriptBus bus;
  SonarBus master;
  master.begin(0);
  for (int k = 0; k < 10000; ++k) bus.wire.emplace_back(0, static_cast<uint8_t>(k * 37));
  for (int k = 0; k < 100; ++k) {
    const int before = bus.reads;
    master.poll(bus.now++, bus);
    EXPECT_LE(bus.reads - before, 16);
  }
}

TEST(FwSonarBus, ABusyPortDelaysButLosesNothing) {
  struct BusyOnce : ScriptBus {
    int refusals = 3;
    bool send(const uint8_t* p, uint8_t n) override {
      if (refusals > 0) return --refusals, false;
      return ScriptBus::send(p, n);
    }
  } bus;
  SonarBus master;
  master.begin(0);
  bus.run(master, 500);
  EXPECT_EQ(bus.triggers().front().bytes[2], 0x11);
  EXPECT_EQ(master.range_mm(0), 500);
}

TEST(FwSonarReport, StatusReportCarriesRangesAndAges) {
  VehicleCore core;
  Settings s;
  settings_defaults(s);
  core.begin(s, 0);
  ScriptBus bus;
  bus.silent[0x14] = true;
  bus.run(core.sonar(), 1000);
  struct Out : Sink {
    std::string text;
    void write(const char* p) override { text += p; }
  } out;
  core.request_status();
  while (core.poll(bus.now, out)) {
  }
  const std::size_t u = out.text.find("|U:");
  ASSERT_NE(u, std::string::npos) << out.text;
  EXPECT_EQ(out.text.substr(u, 20), "|U:500,1200,0,-1|UA:") << out.text;
  // Ages: the newest readings are less than a round old; the silent one never answered.
  EXPECT_NE(out.text.find(",65535>\r\n"), std::string::npos) << out.text;
  EXPECT_LE(out.text.size(), kStatusMax);
}
