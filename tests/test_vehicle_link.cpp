#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iterator>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "control/legacy_convention.hpp"
#include "io/pty.hpp"
#include "io/serial_port.hpp"
#include "io/vehicle_commands.hpp"
#include "io/vehicle_link.hpp"
#include "protocol.h"
#include "sim/lockstep_world.hpp"
#include "vehicle_core.h"

using namespace mecanum;
using io::FirmwareState;
using io::LinkEventKind;
using io::LinkFaultKind;
using io::ReplyKind;
using io::VehicleLink;
using io::VehicleLinkConfig;

namespace {

// A status report as docs/protocol.md shows it, and its values written out by hand.
constexpr char kStatus[] =
    "<Run|V:100.0,-20.5,0.250|W:98.1,102.3,-100.2,-99.7|C:1234,1250,-1240,-1236|O:512.3,-1.2,0."
    "004>";

/// Where hand-written tests "write" the bytes a command returned: nowhere, the replies are typed.
void send(const std::string& bytes) {
  EXPECT_FALSE(bytes.empty());
}

std::vector<LinkFaultKind> faults_in(const std::vector<io::LinkEvent>& events) {
  std::vector<LinkFaultKind> out;
  for (const auto& e : events)
    if (e.kind == LinkEventKind::kFault) out.push_back(e.fault->kind);
  return out;
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t p = 0; (p = s.find(from, p)) != std::string::npos; p += to.size())
    s.replace(p, from.size(), to);
  return s;
}

mecanum_fw::Command parse_fw(const std::string& bytes) {
  EXPECT_FALSE(bytes.empty());
  EXPECT_EQ(bytes.back(), '\n') << bytes;
  const std::string line = bytes.substr(0, bytes.size() - 1);
  mecanum_fw::Command c{};
  EXPECT_EQ(mecanum_fw::parse_line(line.data(), static_cast<uint8_t>(line.size()), c), 0) << line;
  return c;
}

/// The firmware core as the AVR runs it (firmware/avr/main.cpp): the start-up banner after
/// begin(), bytes in, one tick every 10 ms, replies out; the wheels turn by a fixed share of their
/// PWM, enough for the wheel loop and odometry to produce real numbers.
struct Mcu {
  struct Out final : mecanum_fw::Sink {
    std::string text;
    void write(const char* s) override { text += s; }
  };
  mecanum_fw::VehicleCore core;
  Out out;
  uint32_t ms = 0;
  int32_t counts[4] = {0, 0, 0, 0};
  int16_t pwm[4] = {0, 0, 0, 0};

  Mcu() { boot(); }
  /// Power-up or reset: what main() does before its loop.
  void boot() {
    mecanum_fw::Settings s;
    mecanum_fw::settings_defaults(s);
    core.begin(s, ms);
    for (int16_t& p : pwm) p = 0;
    out.text += "\r\n[VER:";
    out.text += mecanum_fw::kVersion;
    out.text += "]\r\n";
  }
  void write(const std::string& bytes) {
    for (char c : bytes) {
      // As the AVR's main loop: no byte while the reply queue is full.
      if (!core.accepting()) drain();
      core.receive(c, ms);
    }
    drain();
  }
  void drain() {
    while (core.poll(ms, out)) {
    }
  }
  std::string read() {
    std::string t;
    t.swap(out.text);
    return t;
  }
  void tick() {
    ms += mecanum_fw::kTickMs;
    for (int i = 0; i < 4; ++i) counts[i] += pwm[i] / 4;
    core.tick(ms, counts, pwm);
    drain();
  }
  [[nodiscard]] double t() const { return ms * 1e-3; }
};

/// The simulated lab (firmware core, physics, radio link with latency) and a link to it, stepped
/// at the host's 100 Hz.
struct Lab {
  sim::LockstepWorld world;
  VehicleLink link;

  static Scene scene() {
    Scene s;
    s.workspace = {-50000, 50000, -50000, 50000};
    s.vehicle_radius = 275;
    return s;
  }
  static sim::WorldConfig noisy(std::uint64_t seed) {
    sim::WorldConfig c;  // the default noise model: radio latency 10..30 ms each way
    c.seed = seed;
    return c;
  }
  explicit Lab(const sim::WorldConfig& cfg, const VehicleLinkConfig& lc = {})
      : world(scene(), cfg), link(lc) {}

  [[nodiscard]] double t() const { return world.now(); }
  void send(const std::string& bytes) { world.host_write(bytes); }
  void step(double dt = 0.01) {
    world.advance(dt);
    link.receive(world.host_read(), world.now());
  }
  /// Steps until `done` or `limit` s passed; true if done.
  template <typename F>
  bool until(F done, double limit = 1.0) {
    for (double end = t() + limit; t() < end;) {
      if (done()) return true;
      step();
    }
    return done();
  }
  /// Drives at `v` for `seconds` at 100 Hz.
  void drive(const Twist2& v, double seconds) {
    for (double end = t() + seconds; t() < end - 1e-9;) {
      send(link.motion(v, t()));
      step();
    }
  }
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// The reply parser

TEST(VehicleReply, EveryReplyForm) {
  EXPECT_EQ(io::parse_reply("ok").kind, ReplyKind::kOk);
  const auto e = io::parse_reply("error:6");
  EXPECT_EQ(e.kind, ReplyKind::kError);
  EXPECT_EQ(e.code, 6);
  const auto a = io::parse_reply("ALARM:1");
  EXPECT_EQ(a.kind, ReplyKind::kAlarm);
  EXPECT_EQ(a.code, 1);
  const auto m = io::parse_reply("[MSG:link timeout, stopping]");
  EXPECT_EQ(m.kind, ReplyKind::kMessage);
  EXPECT_EQ(m.text, "link timeout, stopping");
  const auto v = io::parse_reply("[VER:mecanum-fw 0.1.0]");
  EXPECT_EQ(v.kind, ReplyKind::kVersion);
  EXPECT_EQ(v.text, "mecanum-fw 0.1.0");
  const auto s = io::parse_reply("$4=600.0000");
  EXPECT_EQ(s.kind, ReplyKind::kSetting);
  EXPECT_EQ(s.setting, 4);
  EXPECT_DOUBLE_EQ(s.value, 600.0);
  EXPECT_DOUBLE_EQ(io::parse_reply("$0=0.1363").value, 0.1363);

  const auto r = io::parse_reply(kStatus);
  ASSERT_EQ(r.kind, ReplyKind::kStatus);
  EXPECT_EQ(r.status.state, FirmwareState::kRun);
  EXPECT_DOUBLE_EQ(r.status.ramped.vx, 100.0);
  EXPECT_DOUBLE_EQ(r.status.ramped.vy, -20.5);
  EXPECT_DOUBLE_EQ(r.status.ramped.omega, 0.25);
  const double w[4] = {98.1, 102.3, -100.2, -99.7};
  const std::int64_t c[4] = {1234, 1250, -1240, -1236};
  for (int i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(r.status.wheel_speed[i], w[i]);
    EXPECT_EQ(r.status.counts[i], c[i]);
  }
  EXPECT_DOUBLE_EQ(r.status.odometry.x, 512.3);
  EXPECT_DOUBLE_EQ(r.status.odometry.y, -1.2);
  EXPECT_DOUBLE_EQ(r.status.odometry.phi, 0.004);
  EXPECT_TRUE(r.status.extra.empty());
  for (const char* st : {"Idle", "Timeout", "Alarm"}) {
    std::string line = kStatus;
    line.replace(1, 3, st);
    EXPECT_EQ(io::parse_reply(line).kind, ReplyKind::kStatus) << line;
  }
}

TEST(VehicleReply, UnknownStatusFieldsAreToleratedAndKept) {
  // A newer firmware may add fields (overruns, a reset reason) anywhere after the state.
  const auto r = io::parse_reply(
      "<Idle|R:wdt|V:0.0,0.0,0.000|W:0.0,0.0,0.0,0.0|Ov:3|C:0,0,0,0|O:1.5,2.5,-3.100|Z9:>");
  ASSERT_EQ(r.kind, ReplyKind::kStatus);
  EXPECT_EQ(r.status.state, FirmwareState::kIdle);
  ASSERT_EQ(r.status.extra.size(), 3u);
  EXPECT_EQ(r.status.extra[0].first, "R");
  EXPECT_EQ(r.status.extra[0].second, "wdt");
  EXPECT_EQ(r.status.extra[1].first, "Ov");
  EXPECT_EQ(r.status.extra[1].second, "3");
  EXPECT_EQ(r.status.extra[2].first, "Z9");
  EXPECT_DOUBLE_EQ(r.status.odometry.phi, -3.1);
}

TEST(VehicleReply, SonarRangesAndAges) {
  // Firmware 0.3.0: |U:d0..d3|UA:a0..a3 after |R:, sensors 0x11..0x14 in order.
  const std::string head = "<Run|V:1.0,2.0,3.000|W:1.0,2.0,3.0,4.0|C:1,2,3,4|O:1.0,2.0,3.000|R:0";
  const auto r = io::parse_reply(head + "|U:1230,0,-1,40|UA:12,180,65535,0>");
  ASSERT_EQ(r.kind, ReplyKind::kStatus);
  ASSERT_TRUE(r.status.has_sonar);
  using K = io::SonarReading::Kind;
  EXPECT_EQ(r.status.sonar[0].kind, K::kRange);
  EXPECT_DOUBLE_EQ(r.status.sonar[0].range_mm, 1230.0);
  EXPECT_DOUBLE_EQ(r.status.sonar[0].age_s, 0.012);
  EXPECT_EQ(r.status.sonar[1].kind, K::kNoEcho);
  EXPECT_DOUBLE_EQ(r.status.sonar[1].age_s, 0.18);
  EXPECT_EQ(r.status.sonar[2].kind, K::kDead);
  EXPECT_DOUBLE_EQ(r.status.sonar[2].age_s, 65.535);
  EXPECT_EQ(r.status.sonar[3].kind, K::kRange);
  EXPECT_DOUBLE_EQ(r.status.sonar[3].range_mm, 40.0);
  EXPECT_TRUE(r.status.extra.size() == 1 && r.status.extra[0].first == "R");
  // A 0.2.0 report has no sonar.
  EXPECT_FALSE(io::parse_reply(head + ">").status.has_sonar);
  EXPECT_EQ(io::parse_reply(head + ">").kind, ReplyKind::kStatus);
  // Malformed sonar fields reject the whole report, like any other damaged field.
  for (const std::string bad : {
           "|U:1,2,3|UA:1,2,3,4",                         // three ranges
           "|U:1,2,3,4,5|UA:1,2,3,4",                     // five
           "|U:1,2,3,4|UA:1,2,3",                         // three ages
           "|U:1,2,3,4",                                  // range without age
           "|UA:1,2,3,4",                                 // age without range
           "|U:1.5,2,3,4|UA:1,2,3,4",                     // not an integer
           "|U:-2,2,3,4|UA:1,2,3,4",                      // below -1
           "|U:10000,2,3,4|UA:1,2,3,4",                   // beyond the 4-digit range
           "|U:1,2,3,4|UA:65536,2,3,4",                   // age beyond 16 bit
           "|U:1,2,3,4|UA:-1,2,3,4",                      // negative age
           "|U:+1,2,3,4|UA:1,2,3,4",                      // not the firmware's format
           "|U:01,2,3,4|UA:1,2,3,4",                      // leading zero
           "|U:-0,2,3,4|UA:1,2,3,4",                      // minus zero
           "|U:,2,3,4|UA:1,2,3,4",                        // empty
           "|U:1,2,3,4|UA:1,2,3,4|U:1,2,3,4|UA:1,2,3,4",  // twice
           "|U:1,2,3,4 |UA:1,2,3,4",                      // trailing blank
       }) {
    EXPECT_EQ(io::parse_reply(head + bad + ">").kind, ReplyKind::kGarbage) << bad;
  }
}

TEST(VehicleReply, AnythingElseIsGarbage) {
  const std::string good_tail = "|W:1.0,2.0,3.0,4.0|C:1,2,3,4|O:1.0,2.0,3.000>";
  const std::vector<std::string> bad = {
      "OK",
      "ok ",
      " ok",
      "okay",
      "o",
      "error:",
      "error:x",
      "error:1000",
      "error:-1",
      "error:6 ",
      "ALARM:",
      "ALARM:a",
      "[MSG:unterminated",
      "MSG:x]",
      "[VER:a]b]",
      "[MSG:]x",
      "$=5",
      "$4=",
      "$4=abc",
      "$1000=1",
      "$4=1e3",
      "$4=nan",
      "$4=+5",
      "$ 4=5",
      "V 1 2 3",
      std::string("ok\x01", 3),
      std::string("o\xffk"),
      "<Fly|V:1.0,2.0,3.000" + good_tail,                   // a state we cannot mirror
      "<Run|V:1.0,2.0" + good_tail,                         // too few numbers
      "<Run|V:1.0,2.0,3.0,4.0" + good_tail,                 // too many
      "<Run|V:nan,2.0,3.000" + good_tail,                   // the firmware's "nan"
      "<Run|V:1e3,2.0,3.000" + good_tail,                   // not the firmware's format
      "<Run|V:1.0,,3.000" + good_tail,                      // empty number
      "<Run|V:1.0,2.0,3.000|W:1.0,2.0,3.0,4.0|C:1,2,3,4>",  // O missing
      "<Run|V:1.0,2.0,3.000|W:1.0,2.0,3.0,4.0|W:1.0,2.0,3.0,4.0|C:1,2,3,4|O:1.0,2.0,3.000>",
      "<Run|V:1.0,2.0,3.000|W:1.0,2.0,3.0,4.0|C:1.5,2,3,4|O:1.0,2.0,3.000>",  // half a count
      "<Run|V:1.0,2.0,3.000|X" + good_tail,                                   // field without ':'
      "<Run|V:1.0,2.0,3.000|:5" + good_tail,                               // field without a name
      "<Run|V:1.0,2.0,3.000|a-b:5" + good_tail,                            // bad field name
      "<Run|V:1.0,2.0,3.000|X:<" + good_tail,                              // a second report inside
      "<Run|V:1.0,2.0,3.000" + good_tail.substr(0, good_tail.size() - 1),  // unterminated
      "Run|V:1.0,2.0,3.000" + good_tail,
      "<>",
      "<Run>",
  };
  for (const auto& line : bad) {
    const auto r = io::parse_reply(line);
    EXPECT_EQ(r.kind, ReplyKind::kGarbage) << line;
    EXPECT_EQ(r.text, io::printable(line)) << line;
  }
}

TEST(VehicleReply, MeaningsAndPrintableText) {
  EXPECT_EQ(io::error_meaning(6), "alarm latched: motion refused");
  EXPECT_EQ(io::error_meaning(5), "checksum mismatch");
  EXPECT_EQ(io::error_meaning(42), "unknown error code");
  EXPECT_EQ(io::state_name(FirmwareState::kTimeout), "Timeout");
  EXPECT_EQ(io::printable(std::string("a\x01\\b\xff", 5)), "a\\x01\\x5cb\\xff");
  EXPECT_EQ(io::printable(std::string(100, 'x'), 10), std::string(10, 'x') + "...");
}

// ---------------------------------------------------------------------------------------------
// Line assembly and matching, with hand-written byte streams

namespace {

/// Two motions, $$, $I, S; then the firmware's replies with a status report among them.
struct Script {
  VehicleLink link;
  std::vector<std::string> lines;  ///< what was sent, without the newline
  Script() {
    lines.push_back(link.motion({100, 0, 0}, 0.0));
    lines.push_back(link.motion({100, 0, 0.5}, 0.01));
    lines.push_back(*link.command("$$", 0.02));
    lines.push_back(link.query_version(0.03));
    lines.push_back(link.stop(0.04));
    for (auto& l : lines) l.pop_back();
  }
  static std::string replies(const std::string& eol) {
    return replace_all(std::string("ok\r\n") + kStatus +
                           "\r\nok\r\n$0=0.1363\r\n$1=6.8200\r\nok\r\n"
                           "[VER:mecanum-fw 0.1.0]\r\nok\r\nok\r\n",
                       "\r\n", eol);
  }
  void expect_all_matched(const std::string& what) {
    const auto& c = link.counters();
    EXPECT_EQ(c.sent, 5u) << what;
    EXPECT_EQ(c.acked, 5u) << what;
    EXPECT_EQ(c.garbage, 0u) << what;
    EXPECT_EQ(c.unmatched, 0u) << what;
    EXPECT_EQ(c.lost, 0u) << what;
    EXPECT_EQ(c.status_reports, 1u) << what;
    EXPECT_EQ(link.pending(), 0u) << what;
    EXPECT_FALSE(link.fault()) << what << ": " << io::describe(*link.fault());
    EXPECT_TRUE(link.link_ok(0.05)) << what;
    EXPECT_EQ(link.firmware_state(), FirmwareState::kIdle) << what;  // the ok to S came last
    EXPECT_EQ(link.setting(0), 0.1363) << what;
    EXPECT_EQ(link.setting(1), 6.82) << what;
    EXPECT_FALSE(link.setting(2)) << what;
    EXPECT_EQ(link.firmware_version(), "mecanum-fw 0.1.0") << what;
    ASSERT_TRUE(link.telemetry()) << what;
    EXPECT_DOUBLE_EQ(link.telemetry()->report.wheel_speed[1], 102.3) << what;
    // Each ok answered the command it belongs to, in order.
    std::vector<std::string> answered;
    std::vector<io::CommandKind> kinds;
    for (const auto& e : link.take_events()) {
      if (e.kind == LinkEventKind::kReply && e.reply->kind == ReplyKind::kOk) {
        answered.push_back(e.command);
        kinds.push_back(e.command_kind.value());
      }
    }
    EXPECT_EQ(answered, lines) << what;
    using C = io::CommandKind;
    EXPECT_EQ(kinds,
              (std::vector<C>{C::kMotion, C::kMotion, C::kListSettings, C::kVersion, C::kStop}))
        << what;
  }
};

}  // namespace

TEST(VehicleLinkLines, EveryPairOfSplitPointsCrLfAndLf) {
  for (const std::string eol : {"\r\n", "\n"}) {
    const std::string bytes = Script::replies(eol);
    for (std::size_t i = 0; i <= bytes.size(); ++i) {
      for (std::size_t j = i; j <= bytes.size(); ++j) {
        Script s;
        s.link.receive(std::string_view(bytes).substr(0, i), 0.05);
        s.link.receive(std::string_view(bytes).substr(i, j - i), 0.05);
        s.link.receive(std::string_view(bytes).substr(j), 0.05);
        s.expect_all_matched((eol.size() == 1 ? "LF, split at " : "CRLF, split at ") +
                             std::to_string(i) + ", " + std::to_string(j));
        if (::testing::Test::HasFailure()) return;
      }
    }
    Script one;  // and one byte at a time
    for (char c : bytes) one.link.receive(std::string_view(&c, 1), 0.05);
    one.expect_all_matched("byte by byte");
  }
}

TEST(VehicleLinkLines, OverlongLinesAreGarbageOfBoundedSize) {
  VehicleLinkConfig cfg;
  cfg.max_line = 64;
  for (std::size_t n : {63, 64, 65, 200, 5000}) {
    VehicleLink link(cfg);
    send(link.motion({}, 0));
    // "ok" followed by blanks: a reply only if the whole line is "ok", and never when cut.
    link.receive("ok" + std::string(n - 2, ' ') + "\r\nok\r\n", 0.01);
    EXPECT_EQ(link.counters().garbage, 1u) << n;  // one line, however long
    EXPECT_EQ(link.counters().acked, 1u) << n;    // the next line is read normally
    EXPECT_EQ(link.pending(), 0u) << n;
    const auto events = link.take_events();
    ASSERT_FALSE(events.empty());
    EXPECT_LE(events.front().reply->text.size(), 64u + 3u) << n;  // the log holds a bounded cut
  }
}

TEST(VehicleLinkLines, CrOnlyNonPrintableAndEmptyLines) {
  VehicleLink link;
  send(link.motion({}, 0));
  send(link.motion({}, 0));
  send(link.motion({}, 0));
  // A lost LF costs nothing: CR ends the line too. Empty lines (the banner's leading CRLF) are
  // not replies.
  link.receive("ok\rok\r\n\r\n\n", 0.01);
  EXPECT_EQ(link.counters().acked, 2u);
  // A status report hit by a non-printable byte is garbage: the telemetry keeps its old value.
  std::string hit = kStatus;
  hit[20] = '\x07';
  link.receive(hit + "\r\n", 0.01);
  EXPECT_FALSE(link.telemetry());
  EXPECT_EQ(link.counters().garbage, 1u);
  EXPECT_EQ(link.pending(), 1u);  // a long garbage line is no reply
  link.receive("ok\r\n", 0.01);
  EXPECT_EQ(link.counters().acked, 3u);
}

TEST(VehicleLinkLines, RepliesWithoutACommandAreCountedNotMatched) {
  VehicleLink link;
  link.receive("ok\r\nerror:3\r\n$4=600.0000\r\n", 0.0);
  EXPECT_EQ(link.counters().unmatched, 3u);
  EXPECT_EQ(link.counters().acked, 0u);
  EXPECT_FALSE(link.fault());  // an error:N that answers no motion command rejects no motion
  EXPECT_FALSE(link.link_ok(0.0));
  // The unmatched ok is no acknowledgement for a command sent later.
  send(link.motion({}, 0.1));
  EXPECT_EQ(link.pending(), 1u);
}

TEST(VehicleLinkLines, AGarbledShortReplyKeepsTheMatchingInStep) {
  VehicleLink link;
  send(link.motion({10, 0, 0}, 0));
  const std::string second = link.motion({20, 0, 0}, 0.01);
  link.receive("o\x01\r\nok\r\n", 0.02);  // the first ok hit by noise
  EXPECT_EQ(link.counters().garbage, 1u);
  EXPECT_EQ(link.counters().lost, 1u);
  EXPECT_EQ(link.counters().acked, 1u);
  EXPECT_EQ(link.pending(), 0u);
  EXPECT_FALSE(link.fault());
  EXPECT_TRUE(link.link_ok(0.02));
  std::string answered;
  int lost = 0;
  for (const auto& e : link.take_events()) {
    if (e.reply && e.reply->kind == ReplyKind::kOk) answered = e.command + "\n";
    if (e.kind == LinkEventKind::kReplyLost) {
      ++lost;
      EXPECT_EQ(e.command_kind, io::CommandKind::kMotion);
      EXPECT_FALSE(e.reply);
    }
  }
  EXPECT_EQ(answered, second);
  EXPECT_EQ(lost, 1);
}

TEST(VehicleLinkLines, GarbageBurstsAreAFaultSpreadGarbageIsNot) {
  for (int limit : {0, 1, 5}) {
    VehicleLinkConfig cfg;
    cfg.garbage_limit = limit;
    cfg.garbage_window = 1.0;
    VehicleLink burst(cfg), spread(cfg);
    for (int i = 0; i <= limit; ++i) {
      EXPECT_FALSE(burst.fault()) << limit << " " << i;
      burst.receive("garbage line\n", 0.5 + 0.1 * i);
      spread.receive("garbage line\n", 1.1 * i);  // never more than one per window
    }
    ASSERT_TRUE(burst.fault()) << limit;
    EXPECT_EQ(burst.fault()->kind, LinkFaultKind::kGarbage);
    // The burst goes on: still one fault. A second burst after a clean window: a second one.
    for (int i = 0; i < 50; ++i) burst.receive("garbage line\n", 0.6 + 0.1 * limit + 0.001 * i);
    for (int i = 0; i <= limit; ++i) burst.receive("garbage line\n", 5.0 + 0.01 * i);
    EXPECT_EQ(faults_in(burst.take_events()).size(), 2u) << limit;
    EXPECT_NE(io::describe(*burst.fault()).find("'garbage line'"), std::string::npos);
    if (limit > 0) {  // with 0, every garbage line is one
      EXPECT_FALSE(spread.fault()) << limit;
    }
    EXPECT_EQ(spread.counters().garbage, static_cast<std::uint64_t>(limit + 1));
  }
}

// ---------------------------------------------------------------------------------------------
// Commands

TEST(VehicleLinkCommands, MotionLinesCarryTheTwistTheFirmwareParses) {
  VehicleLink link;
  for (double vx : {0.0, 0.04, -12.34, 100.0, 4999.96, 9999.0, -1e9})
    for (double vy : {0.0, 56.7, -5000.0, 7000.0})
      for (double w : {0.0, -0.5, 0.12345, 100.0, -250.0}) {
        const mecanum_fw::Command c = parse_fw(link.motion({vx, vy, w}, 0));
        ASSERT_EQ(c.type, mecanum_fw::CommandType::kVelocity);
        auto clamp = [](double v, double lim) { return std::max(-lim, std::min(lim, v)); };
        EXPECT_NEAR(c.a, clamp(vx, 5000), 0.05 + 1e-3) << vx;  // 1 decimal, float parse
        EXPECT_NEAR(c.b, clamp(vy, 5000), 0.05 + 1e-3) << vy;
        EXPECT_NEAR(c.c, clamp(w, 100), 5e-5 + 1e-5) << w;  // 4 decimals
      }
  // XOR sums computed by hand (python3 -c "...reduce(lambda a,c:a^ord(c),'S',0)").
  EXPECT_EQ(link.motion({100, 0, 0}, 0), "V 100.0 0.0 0.0000*69\n");
  EXPECT_EQ(link.stop(0), "S*53\n");
  EXPECT_EQ(link.unlock(0), "$X*7C\n");
  EXPECT_EQ(parse_fw(link.stop(0)).type, mecanum_fw::CommandType::kStop);
  EXPECT_EQ(parse_fw(link.unlock(0)).type, mecanum_fw::CommandType::kUnlock);
  EXPECT_EQ(parse_fw(link.query_version(0)).type, mecanum_fw::CommandType::kVersion);
  for (const std::string& l : {link.stop(0), link.unlock(0), link.query_version(0)})
    EXPECT_NE(l.find('*'), std::string::npos) << l;  // checksummed: noise is error:5, not action
  const std::size_t before = link.pending();
  EXPECT_EQ(link.estop(0), "!");
  EXPECT_EQ(link.status_request(0), "?");
  EXPECT_EQ(link.pending(), before);  // real-time characters get no ok
}

TEST(VehicleLinkCommands, ANonFiniteTwistIsSentAsAStop) {
  VehicleLink link;
  for (const Twist2 bad : {Twist2{NAN, 0, 0}, Twist2{0, INFINITY, 0}, Twist2{0, 0, -INFINITY}})
    EXPECT_EQ(parse_fw(link.motion(bad, 0)).type, mecanum_fw::CommandType::kStop);
  EXPECT_EQ(link.counters().invalid_motion, 3u);
}

TEST(VehicleLinkCommands, RawLinesAreCheckedWithTheFirmwaresParser) {
  using K = io::CommandError::Kind;
  VehicleLink link;
  const auto set = link.command("$11=50", 0);
  ASSERT_TRUE(set);
  const mecanum_fw::Command c = parse_fw(*set);
  EXPECT_EQ(c.type, mecanum_fw::CommandType::kSetSetting);
  EXPECT_EQ(c.setting, 11);
  EXPECT_EQ(c.a, 50.0f);
  EXPECT_EQ(link.pending(), 1u);
  // A line that already carries a correct checksum is sent as it is.
  EXPECT_EQ(*link.command("V 100 0 0*47", 0), "V 100 0 0*47\n");
  const std::pair<std::string, io::CommandError> refused[] = {
      {"", {K::kEmpty, 0}},
      {"   ", {K::kEmpty, 0}},
      {"$$\n", {K::kBadCharacter, 0}},
      {"V 1\t2 3", {K::kBadCharacter, 0}},
      {"$$?", {K::kRealTimeCharacter, 0}},
      {"V 1 2 3!", {K::kRealTimeCharacter, 0}},
      {"X", {K::kRefused, mecanum_fw::kErrUnknownCommand}},
      {"V 1 2 3 4", {K::kRefused, mecanum_fw::kErrBadNumber}},
      {"V 9999 0 0", {K::kRefused, mecanum_fw::kErrOutOfRange}},
      {"S*00", {K::kRefused, mecanum_fw::kErrChecksum}},
      {"$1=000000000000000000000000000000000000000000000000000000000001", {K::kTooLong, 0}},
      {"$1=0000000000000000000000000000000000000000000000000000000001*00", {K::kTooLong, 0}},
      {std::string(300, 'V'), {K::kTooLong, 0}},
  };
  for (const auto& [line, want] : refused) {
    const auto r = link.command(line, 0);
    ASSERT_FALSE(r) << line;
    EXPECT_EQ(r.error().kind, want.kind) << line;
    EXPECT_EQ(r.error().firmware_code, want.firmware_code) << line;
    EXPECT_FALSE(io::describe(r.error()).empty());
  }
  EXPECT_EQ(link.pending(), 2u);  // nothing refused was queued
  EXPECT_NE(io::describe(link.command("V 9999 0 0", 0).error()).find("error:3"), std::string::npos);
}

TEST(VehicleLinkCommands, LegacyModeSpeaksTheThesisLineAndNeverWaits) {
  VehicleLinkConfig cfg;
  cfg.legacy = true;
  VehicleLink link(cfg);
  for (const Twist2 v : {Twist2{200, 0, 0}, Twist2{0, 150, 0.3}, Twist2{-100, -100, -1.0}}) {
    const std::string bytes = link.motion(v, 0);
    ASSERT_EQ(bytes.back(), '\n');
    const auto parsed = parse_legacy_line(bytes);
    ASSERT_TRUE(parsed) << bytes << parsed.error();
    const Twist2 back = decode_legacy(LegacyConvention::vendor(), *parsed);
    EXPECT_NEAR(back.vx, v.vx, 0.5 + 0.03) << bytes;  // whole mm/s, 4-decimal angle
    EXPECT_NEAR(back.vy, v.vy, 0.5 + 0.03) << bytes;
    EXPECT_NEAR(back.omega, v.omega, 5e-5) << bytes;
    EXPECT_EQ(parse_fw(bytes).type, mecanum_fw::CommandType::kLegacy);  // our firmware too
  }
  const auto zero = parse_legacy_line(link.stop(0));
  ASSERT_TRUE(zero);
  EXPECT_EQ(zero->speed, 0);
  EXPECT_EQ(link.estop(0), link.stop(0));  // no E-stop in the thesis' firmware
  EXPECT_EQ(link.unlock(0), "");
  EXPECT_EQ(link.query_version(0), "");
  EXPECT_EQ(link.status_request(0), "");
  EXPECT_EQ(link.command("$$", 0).error().kind, io::CommandError::Kind::kLegacyMode);
  EXPECT_EQ(link.pending(), 0u);
  // It never answers, and that is no fault.
  for (double t = 0; t < 10; t += 0.01) link.receive("", t);
  EXPECT_TRUE(link.link_ok(10.0));
  EXPECT_FALSE(link.fault());
}

// ---------------------------------------------------------------------------------------------
// link_ok and the faults, with hand-written replies

TEST(VehicleLinkFaults, AliveOnlyWhileMotionIsAcknowledgedWithOk) {
  VehicleLink link;
  EXPECT_FALSE(link.link_ok(0));  // nothing acknowledged yet
  send(link.motion({100, 0, 0}, 0));
  EXPECT_FALSE(link.link_ok(0.01));
  link.receive("ok\r\n", 0.02);
  EXPECT_TRUE(link.link_ok(0.02));
  EXPECT_EQ(link.last_motion_ack_time(), 0.02);
  EXPECT_EQ(link.firmware_state(), FirmwareState::kRun);
  const std::string rejected = link.motion({100, 0, 0}, 0.03);
  link.receive("error:2\r\n", 0.04);
  ASSERT_TRUE(link.fault());
  EXPECT_EQ(link.fault()->kind, LinkFaultKind::kMotionRejected);
  EXPECT_EQ(link.fault()->code, 2);
  EXPECT_EQ(link.fault()->detail + "\n", rejected);
  EXPECT_FALSE(link.link_ok(0.04));
  link.clear_fault();
  EXPECT_FALSE(link.link_ok(0.04));  // the newest answer is still a rejection
  send(link.motion({100, 0, 0}, 0.05));
  link.receive("ok\r\n", 0.06);
  EXPECT_TRUE(link.link_ok(0.06));
  // A rejected setting is no motion fault (the caller reads it from the events).
  ASSERT_TRUE(link.command("$4=99999", 0.07));
  link.receive("error:8\r\n", 0.08);
  EXPECT_FALSE(link.fault());
  EXPECT_EQ(link.counters().rejected, 2u);
  EXPECT_FALSE(link.setting(4));
  EXPECT_TRUE(link.link_ok(0.08));
}

TEST(VehicleLinkFaults, SilenceIsAFaultWithinAckTimeoutPlusOnePeriod) {
  const double period = 0.01;
  for (double ack : {0.05, 0.1, 0.3, 1.0}) {
    for (double phase : {0.0, 0.0025, 0.0099}) {
      VehicleLinkConfig cfg;
      cfg.ack_timeout = ack;
      cfg.max_pending = 1000;  // here the time decides, not the queue
      VehicleLink link(cfg);
      send(link.motion({}, 0));
      link.receive("ok\r\n", 0.005);
      const double first_unanswered = period + phase;
      double t = first_unanswered;
      for (; t < 3.0 && !link.fault(); t += period) {
        send(link.motion({50, 0, 0}, t));
        link.receive("", t);
        if (!link.fault()) {
          EXPECT_TRUE(link.link_ok(t)) << ack << " " << t;
        }
      }
      ASSERT_TRUE(link.fault()) << ack;
      EXPECT_EQ(link.fault()->kind, LinkFaultKind::kSilent);
      EXPECT_GT(link.fault()->t, first_unanswered + ack - 1e-9) << ack << " " << phase;
      EXPECT_LE(link.fault()->t, first_unanswered + ack + period + 1e-9) << ack << " " << phase;
      EXPECT_FALSE(link.link_ok(link.fault()->t));
      EXPECT_NE(io::describe(*link.fault()).find("no reply within"), std::string::npos);
      // Given up on, not kept: the queue holds nothing older than ack_timeout.
      EXPECT_LE(link.pending(), static_cast<std::size_t>(std::ceil(ack / period)) + 1);
    }
  }
}

TEST(VehicleLinkFaults, AFullQueueIsTheSilentFaultToo) {
  VehicleLinkConfig cfg;
  cfg.max_pending = 4;
  cfg.ack_timeout = 10;  // only the queue can decide
  VehicleLink link(cfg);
  for (int i = 0; i < 4; ++i) send(link.motion({}, 0.01 * i));
  EXPECT_FALSE(link.fault());
  send(link.motion({}, 0.04));
  ASSERT_TRUE(link.fault());
  EXPECT_EQ(link.fault()->kind, LinkFaultKind::kSilent);
  EXPECT_EQ(link.pending(), 4u);
  for (int i = 5; i < 100; ++i) send(link.motion({}, 0.01 * i));
  EXPECT_EQ(link.pending(), 4u);
  EXPECT_EQ(link.counters().lost, 96u);
  EXPECT_EQ(faults_in(link.take_events()).size(), 1u);  // one fault per silent spell
}

TEST(VehicleLinkFaults, RealTimeCharactersExpectTheirAnswers) {
  VehicleLink quiet;
  send(quiet.estop(1.0));
  quiet.receive("", 1.2);
  EXPECT_FALSE(quiet.fault());
  quiet.receive("", 1.31);
  ASSERT_TRUE(quiet.fault());
  EXPECT_EQ(quiet.fault()->kind, LinkFaultKind::kSilent);  // an unconfirmed E-stop

  VehicleLink asked;
  send(asked.status_request(0));
  asked.receive("", 0.31);
  ASSERT_TRUE(asked.fault());
  EXPECT_EQ(asked.fault()->kind, LinkFaultKind::kSilent);

  VehicleLink confirmed;
  send(confirmed.estop(0));
  confirmed.receive("ALARM:1\r\n", 0.01);
  ASSERT_TRUE(confirmed.fault());
  EXPECT_EQ(confirmed.fault()->kind, LinkFaultKind::kAlarm);
  EXPECT_EQ(confirmed.fault()->code, 1);
  EXPECT_TRUE(confirmed.fault()->requested);
  EXPECT_EQ(confirmed.firmware_state(), FirmwareState::kAlarm);
  confirmed.receive("", 5.0);
  EXPECT_EQ(faults_in(confirmed.take_events()).size(), 1u);

  VehicleLink twice;  // each '!' gets its own ALARM:1; a third one nobody sent is noise
  send(twice.estop(0));
  send(twice.estop(0.01));
  twice.receive("ALARM:1\r\nALARM:1\r\nALARM:1\r\n", 0.02);
  std::vector<bool> requested;
  for (const auto& e : twice.take_events())
    if (e.kind == LinkEventKind::kFault) requested.push_back(e.fault->requested);
  EXPECT_EQ(requested, (std::vector<bool>{true, true, false}));
  twice.receive("", 1.0);
  EXPECT_TRUE(faults_in(twice.take_events()).empty());  // none left waiting

  VehicleLink noise;  // an ALARM the host did not ask for: a '!' made by radio noise
  noise.receive("ALARM:1\r\n", 0.01);
  ASSERT_TRUE(noise.fault());
  EXPECT_FALSE(noise.fault()->requested);
  EXPECT_NE(io::describe(*noise.fault()).find("not sent by the host"), std::string::npos);
}

TEST(VehicleLinkFaults, TheFirstFaultIsLatchedLaterOnesAreEvents) {
  VehicleLink link;
  send(link.motion({}, 0));
  link.receive("ok\r\n", 0.01);
  link.receive("ALARM:1\r\n", 0.02);
  send(link.motion({}, 0.03));
  link.receive("error:6\r\n[MSG:link timeout, stopping]\r\n", 0.04);
  ASSERT_TRUE(link.fault());
  EXPECT_EQ(link.fault()->kind, LinkFaultKind::kAlarm);
  EXPECT_EQ(faults_in(link.take_events()),
            (std::vector<LinkFaultKind>{LinkFaultKind::kAlarm, LinkFaultKind::kMotionRejected,
                                        LinkFaultKind::kWatchdogTimeout}));
  EXPECT_EQ(link.firmware_state(), FirmwareState::kTimeout);
  link.clear_fault();
  EXPECT_FALSE(link.fault());
  link.receive("[MSG:defaults loaded]\r\n", 0.05);  // a message, no fault
  EXPECT_FALSE(link.fault());
}

TEST(VehicleLinkFaults, AnUnaskedVersionIsAStartUpBeforeMotionAndARebootAfter) {
  VehicleLink link;
  link.receive("\r\n[VER:mecanum-fw 0.1.0]\r\n[MSG:defaults loaded]\r\n", 0);
  EXPECT_FALSE(link.fault());
  EXPECT_EQ(link.firmware_version(), "mecanum-fw 0.1.0");
  EXPECT_EQ(link.firmware_state(), FirmwareState::kIdle);
  send(link.query_version(0.1));  // asked for: no reboot
  link.receive("[VER:mecanum-fw 0.1.0]\r\nok\r\n", 0.11);
  send(link.motion({}, 0.2));
  link.receive("ok\r\n", 0.21);
  EXPECT_FALSE(link.fault());
  send(link.motion({}, 0.3));
  send(link.motion({}, 0.31));
  link.receive("\r\n[VER:mecanum-fw 0.2.0]\r\n", 0.32);
  ASSERT_TRUE(link.fault());
  EXPECT_EQ(link.fault()->kind, LinkFaultKind::kReboot);
  EXPECT_EQ(link.fault()->detail, "mecanum-fw 0.2.0");
  EXPECT_EQ(link.pending(), 0u);  // the reset swallowed them
  EXPECT_EQ(link.counters().lost, 2u);
  EXPECT_EQ(link.firmware_state(), FirmwareState::kIdle);
  EXPECT_FALSE(link.link_ok(0.32));
}

TEST(VehicleLinkFaults, DisconnectedDescriptionsAndBoundedEvents) {
  VehicleLink link;
  send(link.motion({}, 0));
  link.report_disconnected("read: Input/output error", 0.1);
  ASSERT_TRUE(link.fault());
  EXPECT_EQ(link.fault()->kind, LinkFaultKind::kDisconnected);
  EXPECT_EQ(link.pending(), 0u);
  EXPECT_EQ(io::describe(*link.fault()),
            "the vehicle's serial port is gone: read: Input/output error");
  for (double t = 0.11; t < 1; t += 0.01) link.report_disconnected("still gone", t);
  EXPECT_EQ(faults_in(link.take_events()).size(), 1u);  // one outage, one fault
  EXPECT_FALSE(link.link_ok(1.0));
  io::LinkFault f;
  f.kind = LinkFaultKind::kMotionRejected;
  f.code = 6;
  f.detail = "V 100.0 0.0 0.0000*69";
  EXPECT_EQ(io::describe(f),
            "firmware rejected a motion command: error:6 (alarm latched: motion refused) to "
            "'V 100.0 0.0 0.0000*69'");
  EXPECT_EQ(io::fault_name(LinkFaultKind::kWatchdogTimeout), "watchdog_timeout");
  for (auto k : {LinkFaultKind::kAlarm, LinkFaultKind::kSilent, LinkFaultKind::kReboot,
                 LinkFaultKind::kGarbage}) {
    f.kind = k;
    EXPECT_FALSE(io::describe(f).empty());
    EXPECT_NE(io::fault_name(k), "unknown");
  }

  VehicleLinkConfig cfg;
  cfg.max_events = 10;
  VehicleLink small(cfg);
  for (int i = 0; i < 100; ++i) small.receive(std::string(kStatus) + "\r\n", 0.01 * i);
  const auto events = small.take_events();
  EXPECT_EQ(events.size(), 10u);
  EXPECT_DOUBLE_EQ(events.back().t, 0.99);  // the newest are kept
  EXPECT_EQ(small.counters().events_dropped, 90u);
  EXPECT_TRUE(small.take_events().empty());
}

// ---------------------------------------------------------------------------------------------
// Against the real firmware core (the code that runs on the AVR)

TEST(VehicleLinkFirmware, AcknowledgedMotionKeepsTheLinkAlive) {
  for (std::uint64_t seed : {1, 2, 3, 4}) {
    Lab lab(Lab::noisy(seed));
    bool acked = false;
    int ok_ticks = 0;
    for (int k = 0; k < 300; ++k) {  // 3 s at 100 Hz
      lab.send(lab.link.motion({100, 50, 0.2}, lab.t()));
      lab.step();
      acked = acked || lab.link.counters().acked > 0;
      if (acked) {
        ASSERT_TRUE(lab.link.link_ok(lab.t())) << "seed " << seed << " t " << lab.t();
        ++ok_ticks;
      }
    }
    EXPECT_GE(ok_ticks, 290) << seed;  // the first ok within 0.1 s (radio 10..30 ms each way)
    EXPECT_FALSE(lab.link.fault()) << io::describe(*lab.link.fault());
    const auto& c = lab.link.counters();
    EXPECT_EQ(c.sent, 300u);
    EXPECT_EQ(c.acked + lab.link.pending(), 300u);
    EXPECT_LE(lab.link.pending(), 8u);  // in flight: at most ~80 ms of commands
    EXPECT_EQ(c.garbage + c.unmatched + c.lost + c.rejected, 0u);
    EXPECT_EQ(lab.link.firmware_state(), FirmwareState::kRun);
    EXPECT_EQ(lab.world.vehicle().firmware().state(), mecanum_fw::State::kRun);
  }
}

TEST(VehicleLinkFirmware, EStopAlarmRejectionAndUnlock) {
  for (std::uint64_t seed : {1, 2, 3}) {
    Lab lab(Lab::noisy(seed));
    lab.drive({150, 0, 0}, 0.5);
    ASSERT_TRUE(lab.link.link_ok(lab.t()));
    lab.send(lab.link.estop(lab.t()));
    ASSERT_TRUE(lab.until([&] { return lab.link.fault().has_value(); }, 0.2)) << seed;
    EXPECT_EQ(lab.link.fault()->kind, LinkFaultKind::kAlarm) << io::describe(*lab.link.fault());
    EXPECT_TRUE(lab.link.fault()->requested);
    EXPECT_EQ(lab.link.firmware_state(), FirmwareState::kAlarm);
    EXPECT_EQ(lab.world.vehicle().firmware().state(), mecanum_fw::State::kAlarm);
    EXPECT_FALSE(lab.link.link_ok(lab.t()));
    lab.step(0.1);  // oks to motion already in flight before the '!'
    lab.link.clear_fault();

    lab.send(lab.link.motion({150, 0, 0}, lab.t()));
    ASSERT_TRUE(lab.until([&] { return lab.link.fault().has_value(); }, 0.2)) << seed;
    EXPECT_EQ(lab.link.fault()->kind, LinkFaultKind::kMotionRejected);
    EXPECT_EQ(lab.link.fault()->code, 6);
    EXPECT_NE(io::describe(*lab.link.fault())
                  .find("firmware rejected a motion command: error:6 (alarm latched: motion "
                        "refused)"),
              std::string::npos);
    EXPECT_FALSE(lab.link.link_ok(lab.t()));

    lab.link.clear_fault();  // the service's unlock: clear, then $X
    lab.send(lab.link.unlock(lab.t()));
    ASSERT_TRUE(lab.until([&] { return lab.link.pending() == 0; }, 0.2));
    EXPECT_FALSE(lab.link.fault());
    EXPECT_EQ(lab.link.firmware_state(), FirmwareState::kIdle);
    EXPECT_EQ(lab.world.vehicle().firmware().state(), mecanum_fw::State::kIdle);
    EXPECT_FALSE(lab.link.link_ok(lab.t()));  // not before a motion command is acknowledged
    lab.send(lab.link.motion({150, 0, 0}, lab.t()));
    ASSERT_TRUE(lab.until([&] { return lab.link.link_ok(lab.t()); }, 0.2));
    EXPECT_EQ(lab.link.firmware_state(), FirmwareState::kRun);
    EXPECT_FALSE(lab.link.fault());
  }
}

TEST(VehicleLinkFirmware, ASilencedLinkIsSilentWithinAckTimeoutPlusOnePeriod) {
  const double period = 0.01;
  for (double ack : {0.1, 0.2, 0.3}) {
    for (double offset : {0.0, 0.003, 0.007}) {
      for (std::uint64_t seed : {1, 2}) {
        VehicleLinkConfig cfg;
        cfg.ack_timeout = ack;
        Lab lab(Lab::noisy(seed), cfg);
        lab.drive({100, 0, 0}, 1.0);
        lab.step(offset);  // commands now leave at another phase of the firmware's tick
        ASSERT_TRUE(lab.link.link_ok(lab.t()));
        sim::LinkConfig dead = Lab::noisy(seed).link;
        dead.loss = 1.0;  // host -> vehicle: every byte lost from now on
        lab.world.set_link(dead);
        const double first_lost = lab.t();
        while (!lab.link.fault() && lab.t() < first_lost + 2.0) {
          const double t = lab.t();
          if (t - first_lost < ack - 1e-9) {
            ASSERT_TRUE(lab.link.link_ok(t)) << ack << " " << offset << " " << t;
          }
          lab.send(lab.link.motion({100, 0, 0}, t));
          lab.step();
        }
        ASSERT_TRUE(lab.link.fault());
        const auto& f = *lab.link.fault();
        EXPECT_EQ(f.kind, LinkFaultKind::kSilent) << io::describe(f);
        EXPECT_GT(f.t, first_lost + ack - 1e-9) << ack << " " << offset << " " << seed;
        EXPECT_LE(f.t, first_lost + ack + period + 1e-9) << ack << " " << offset << " " << seed;
        EXPECT_FALSE(lab.link.link_ok(lab.t()));
        // The firmware's own watchdog fires later ($10 = 500 ms) and its report still arrives.
        lab.until([&] { return lab.link.firmware_state() == FirmwareState::kTimeout; }, 1.0);
        EXPECT_EQ(lab.link.firmware_state(), FirmwareState::kTimeout);
        EXPECT_EQ(lab.world.vehicle().firmware().state(), mecanum_fw::State::kTimeout);
        const auto kinds = faults_in(lab.link.take_events());
        EXPECT_NE(std::find(kinds.begin(), kinds.end(), LinkFaultKind::kWatchdogTimeout),
                  kinds.end());
      }
    }
  }
}

TEST(VehicleLinkFirmware, TheFirmwaresWatchdogReportIsAFault) {
  for (int timeout_ms : {100, 200, 500}) {
    Lab lab(sim::WorldConfig::ideal_world());
    lab.send(*lab.link.command("$10=" + std::to_string(timeout_ms), lab.t()));
    ASSERT_TRUE(lab.until([&] { return lab.link.pending() == 0; }, 0.1));
    EXPECT_EQ(lab.link.setting(10), timeout_ms);
    lab.drive({100, 0, 0}, 0.5);
    const double last_motion = lab.t() - 0.01;  // the last command left one step ago
    ASSERT_TRUE(lab.link.link_ok(lab.t()));
    // The host goes quiet (e.g. its loop hangs): no commands, but the link itself works.
    ASSERT_TRUE(lab.until([&] { return lab.link.fault().has_value(); }, 2.0));
    const auto& f = *lab.link.fault();
    EXPECT_EQ(f.kind, LinkFaultKind::kWatchdogTimeout) << io::describe(f);
    EXPECT_GE(f.t, last_motion + timeout_ms * 1e-3);
    // One firmware tick, the report's ~5 ms on the wire, one host step.
    EXPECT_LE(f.t, last_motion + timeout_ms * 1e-3 + 0.01 + 0.006 + 0.01 + 1e-9);
    EXPECT_EQ(lab.link.firmware_state(), FirmwareState::kTimeout);
    EXPECT_EQ(lab.world.vehicle().firmware().state(), mecanum_fw::State::kTimeout);
    EXPECT_FALSE(lab.link.link_ok(lab.t()));
    EXPECT_NE(io::describe(f).find("[MSG:link timeout, stopping]"), std::string::npos);
  }
}

TEST(VehicleLinkFirmware, ARebootMidRunIsAFaultWhereverItCutsALine) {
  const std::string probe = VehicleLink().motion({120, -30, 0.1}, 0);
  for (std::size_t cut = 0; cut <= probe.size(); ++cut) {
    Mcu mcu;
    VehicleLink link;
    link.receive(mcu.read(), mcu.t());  // the start-up banner: no fault
    ASSERT_FALSE(link.fault());
    ASSERT_EQ(link.firmware_version(), mecanum_fw::kVersion);
    for (int k = 0; k < 50; ++k) {
      mcu.write(link.motion({120, -30, 0.1}, mcu.t()));
      mcu.tick();
      link.receive(mcu.read(), mcu.t());
    }
    ASSERT_TRUE(link.link_ok(mcu.t()));
    // The MCU resets (brown-out, its own watchdog) while a command is on its way.
    const std::string bytes = link.motion({120, -30, 0.1}, mcu.t());
    mcu.write(bytes.substr(0, cut));
    mcu.boot();
    mcu.write(bytes.substr(cut));
    mcu.tick();
    link.receive(mcu.read(), mcu.t());
    ASSERT_TRUE(link.fault()) << cut;
    EXPECT_EQ(link.fault()->kind, LinkFaultKind::kReboot) << cut;
    EXPECT_EQ(link.firmware_state(), FirmwareState::kIdle) << cut;
    EXPECT_FALSE(link.link_ok(mcu.t()));
    // Recovery: the service clears the fault and drives again.
    link.clear_fault();
    for (int k = 0; k < 5; ++k) {
      mcu.write(link.motion({120, -30, 0.1}, mcu.t()));
      mcu.tick();
      link.receive(mcu.read(), mcu.t());
    }
    EXPECT_TRUE(link.link_ok(mcu.t())) << cut;
    EXPECT_EQ(mcu.core.state(), mecanum_fw::State::kRun);
  }
}

TEST(VehicleLinkFirmware, StatusReportsEqualTheCoresOwnValues) {
  for (const Twist2 v : {Twist2{150, -60, 0.3}, Twist2{-200, 0, 0}, Twist2{0, 0, -1.2}}) {
    Mcu mcu;
    VehicleLink link;
    for (int k = 0; k < 200; ++k) {
      mcu.write(link.motion(v, mcu.t()));
      mcu.tick();
      link.receive(mcu.read(), mcu.t());
      if (k % 37 != 36) continue;
      // '?' is answered the moment it arrives: the core's values of this very moment.
      mcu.write(link.status_request(mcu.t()));
      link.receive(mcu.read(), mcu.t());
      ASSERT_TRUE(link.telemetry());
      const auto& r = link.telemetry()->report;
      EXPECT_EQ(link.telemetry()->t, mcu.t());
      const mecanum_fw::BodyTwist ramped = mcu.core.ramped();
      EXPECT_NEAR(r.ramped.vx, ramped.vx, 0.05 + 1e-4);  // printed with 1 decimal
      EXPECT_NEAR(r.ramped.vy, ramped.vy, 0.05 + 1e-4);
      EXPECT_NEAR(r.ramped.omega, ramped.omega, 5e-4 + 1e-6);  // 3 decimals
      for (int i = 0; i < 4; ++i) {
        EXPECT_NEAR(r.wheel_speed[i], mcu.core.wheel_speed()[i], 0.05 + 1e-4) << i;
        EXPECT_EQ(r.counts[i], mcu.counts[i]) << i;
      }
      EXPECT_NEAR(r.odometry.x, mcu.core.odom_x(), 0.05 + 1e-4);
      EXPECT_NEAR(r.odometry.y, mcu.core.odom_y(), 0.05 + 1e-4);
      EXPECT_NEAR(r.odometry.phi, mcu.core.odom_phi(), 5e-4 + 1e-6);
      EXPECT_EQ(r.state, FirmwareState::kRun);
    }
    // The numbers were real: the wheels turned.
    ASSERT_TRUE(link.telemetry());
    double sum = 0;
    for (double w : link.telemetry()->report.wheel_speed) sum += std::abs(w);
    EXPECT_GT(sum, 100.0);
    EXPECT_FALSE(link.fault());
    EXPECT_EQ(link.counters().status_reports, 5u);
  }
}

TEST(VehicleLinkFirmware, PeriodicTelemetryInTheSimulatedLab) {
  for (std::uint64_t seed : {1, 2}) {
    Lab lab(Lab::noisy(seed));
    lab.send(*lab.link.command("$11=50", lab.t()));
    lab.drive({200, 100, 0.4}, 2.0);
    EXPECT_EQ(lab.link.setting(11), 50.0);
    const auto before = lab.link.counters().status_reports;
    lab.drive({200, 100, 0.4}, 1.0);
    const auto per_second = lab.link.counters().status_reports - before;
    EXPECT_GE(per_second, 19u);  // every 50 ms
    EXPECT_LE(per_second, 21u);
    // At rest the core's values stand still, so the last report must show them exactly.
    lab.send(lab.link.stop(lab.t()));
    for (int k = 0; k < 200; ++k) lab.step();
    ASSERT_TRUE(lab.link.telemetry());
    const auto& r = lab.link.telemetry()->report;
    const auto& fw = lab.world.vehicle().firmware();
    EXPECT_EQ(r.state, FirmwareState::kIdle);
    EXPECT_NEAR(r.odometry.x, fw.odom_x(), 0.05 + 1e-4);
    EXPECT_NEAR(r.odometry.y, fw.odom_y(), 0.05 + 1e-4);
    EXPECT_NEAR(r.odometry.phi, fw.odom_phi(), 5e-4 + 1e-6);
    EXPECT_GT(std::hypot(r.odometry.x, r.odometry.y), 300.0);  // it did drive
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(r.wheel_speed[i], fw.wheel_speed()[i], 0.05 + 1e-4);
    EXPECT_GE(lab.t() - lab.link.telemetry()->t, 0.0);
    EXPECT_LE(lab.t() - lab.link.telemetry()->t, 0.05 + 0.06 + 0.03);  // period + radio + wire
    // The stop ends the motion; the watchdog only guards Run, so no fault follows.
    EXPECT_FALSE(lab.link.fault()) << io::describe(*lab.link.fault());
  }
}

// ---------------------------------------------------------------------------------------------
// End to end over a real pty: the bytes cross the kernel as they do to /dev/rfcomm0

TEST(VehicleLinkPty, TalksToTheFirmwareCoreThroughARealSerialPort) {
  auto pty = io::Pty::open();
  ASSERT_TRUE(pty) << pty.error();
  io::Pty vehicle = std::move(pty).take();
  auto opened = io::SerialPort::open(vehicle.path(), 57600);
  ASSERT_TRUE(opened) << opened.error();
  io::SerialPort port = std::move(opened).take();
  Mcu mcu;
  VehicleLink link;
  // One exchange: host bytes through the kernel to the core, its replies back, until the link
  // has what `done` wants (bounded by wall time; the link's own time is the MCU's).
  auto exchange = [&](const std::string& bytes, auto done) {
    if (!bytes.empty()) {
      EXPECT_TRUE(port.write(bytes));
    }
    for (auto end = std::chrono::steady_clock::now() + std::chrono::seconds(2);
         std::chrono::steady_clock::now() < end;) {
      mcu.write(vehicle.read());
      vehicle.write(mcu.read());
      auto got = port.read_available();
      EXPECT_TRUE(got) << got.error();
      if (got) link.receive(*got, mcu.t());
      if (done()) return true;
      std::this_thread::yield();
    }
    return false;
  };
  ASSERT_TRUE(exchange(link.query_version(mcu.t()), [&] { return link.pending() == 0; }));
  EXPECT_EQ(link.firmware_version(), mecanum_fw::kVersion);
  for (int k = 0; k < 20; ++k) {
    ASSERT_TRUE(exchange(link.motion({100, 0, 0}, mcu.t()), [&] { return link.pending() == 0; }));
    mcu.tick();
    EXPECT_TRUE(link.link_ok(mcu.t()));
  }
  ASSERT_TRUE(exchange(link.estop(mcu.t()), [&] { return link.fault().has_value(); }));
  EXPECT_EQ(link.fault()->kind, LinkFaultKind::kAlarm);
  EXPECT_EQ(link.counters().acked, 21u);
  EXPECT_EQ(link.counters().garbage, 0u);
}

// ---------------------------------------------------------------------------------------------
// Whatever arrives: bounded, counted, consistent

TEST(VehicleLinkRobustness, RandomBytesNeverBreakTheBooks) {
  std::mt19937_64 rng(7);
  const std::string pieces[] = {"ok",  "error:", "ALARM:1", "[MSG:", "[VER:", "<Run|V:",
                                "$4=", "1.5,",   "|W:",     ">",     "]",     "\r\n",
                                "\n",  "\r",     "-",       "0",     "9",     "\x01\xff"};
  VehicleLinkConfig cfg;
  cfg.max_pending = 16;
  cfg.max_events = 100;
  VehicleLink link(cfg);
  double t = 0;
  for (int k = 0; k < 20000; ++k) {
    t += 0.01;
    if (rng() % 3 == 0) send(link.motion({100, 0, 0}, t));
    if (rng() % 17 == 0) (void)link.command("$$", t);
    if (rng() % 29 == 0) send(link.estop(t));
    if (rng() % 31 == 0) send(link.status_request(t));
    std::string bytes;
    for (int n = static_cast<int>(rng() % 8); n > 0; --n) {
      if (rng() % 4 == 0)
        bytes += static_cast<char>(rng() & 0xFF);
      else
        bytes += pieces[rng() % std::size(pieces)];
    }
    link.receive(bytes, t);
    if (rng() % 500 == 0) link.clear_fault();
    const auto& c = link.counters();
    // Every command waiting for ok / error:N leaves the queue exactly one way.
    ASSERT_EQ(c.sent, c.acked + c.rejected + c.lost + link.pending()) << k;
    ASSERT_LE(link.pending(), cfg.max_pending);
    if (k % 50 == 0) {
      ASSERT_LE(link.take_events().size(), cfg.max_events);
    }
  }
  EXPECT_GT(link.counters().garbage, 1000u);
  EXPECT_GT(link.counters().acked, 10u);  // some lines were clean replies, and matched
}

TEST(VehicleLinkRobustness, ANoisyRadioRaisesNamedFaultsOnly) {
  for (std::uint64_t seed : {1, 2, 3}) {
    sim::WorldConfig cfg = Lab::noisy(seed);
    cfg.link.corruption = 2e-3;  // both directions: a flipped bit every ~500 bytes
    Lab lab(cfg);
    std::vector<LinkFaultKind> seen;
    for (int k = 0; k < 1000; ++k) {
      lab.send(lab.link.motion({100, 0, 0}, lab.t()));
      lab.step();
      for (auto f : faults_in(lab.link.take_events())) seen.push_back(f);
      if (lab.link.fault()) {
        // What the service would do: the controlled recovery, and on.
        lab.link.clear_fault();
        lab.send(lab.link.unlock(lab.t()));
      }
      const auto& c = lab.link.counters();
      ASSERT_EQ(c.sent, c.acked + c.rejected + c.lost + lab.link.pending());
    }
    EXPECT_FALSE(seen.empty()) << seed;  // the noise was felt
    for (auto f : seen) {
      // Checksums turn corrupted commands into error:N (rejections), a space flipped into '!'
      // is an E-stop nobody sent, corrupted replies are garbage or lost answers.
      EXPECT_TRUE(f == LinkFaultKind::kMotionRejected || f == LinkFaultKind::kAlarm ||
                  f == LinkFaultKind::kGarbage || f == LinkFaultKind::kSilent ||
                  f == LinkFaultKind::kWatchdogTimeout)
          << io::fault_name(f);
    }
    const auto& c = lab.link.counters();
    EXPECT_GT(c.acked, 800u) << seed;
    EXPECT_GT(c.rejected, 10u) << seed;  // ~5 % of the commands fail their checksum
    // Garbled replies are taken as the lost answer of the oldest command: the matching stays in
    // step (0 unmatched replies in these seeds; a merged line can cost one).
    EXPECT_LE(c.unmatched, 2u) << seed;
  }
}

TEST(VehicleLinkFirmware, TheSettingsListingEqualsTheCoresSettings) {
  Mcu mcu;
  VehicleLink link;
  link.receive(mcu.read(), mcu.t());
  mcu.write(*link.command("$$", mcu.t()));
  link.receive(mcu.read(), mcu.t());
  EXPECT_EQ(link.pending(), 0u);
  EXPECT_EQ(link.counters().unmatched, 0u);
  ASSERT_TRUE(link.last_reply_time());
  EXPECT_EQ(*link.last_reply_time(), mcu.t());
  for (uint8_t i = 0; i < mecanum_fw::kSettingCount; ++i) {
    ASSERT_TRUE(link.setting(i)) << int(i);
    EXPECT_NEAR(*link.setting(i), mecanum_fw::setting_get(mcu.core.settings(), i), 5e-5 + 1e-6)
        << int(i);  // listed with 4 decimals
  }
  EXPECT_FALSE(link.setting(mecanum_fw::kSettingCount));
  // A value the firmware rejects leaves the known value alone; one it accepts replaces it.
  mcu.write(*link.command("$4=99999", mcu.t()));
  mcu.write(*link.command("$4=450", mcu.t()));
  link.receive(mcu.read(), mcu.t());
  EXPECT_EQ(link.counters().rejected, 1u);
  EXPECT_EQ(link.setting(4), 450.0);
  EXPECT_EQ(mcu.core.settings().wheel_limit, 450.0f);
  EXPECT_FALSE(link.fault());
}

TEST(VehicleLinkPty, ThroughSerialLinkAsTheRealTimeRunUsesIt) {
  // io::SerialLink speaks in lines: send_line() appends the newline, poll_lines() strips it. The
  // link's bytes map onto that one to one ('!' and '?' then carry a newline, which ends an empty
  // line: no reply, no effect).
  auto pty = io::Pty::open();
  ASSERT_TRUE(pty) << pty.error();
  io::Pty vehicle = std::move(pty).take();
  io::SerialLink serial(vehicle.path(), 57600);
  ASSERT_TRUE(serial.ensure_open()) << serial.last_error();
  Mcu mcu;
  VehicleLink link;
  auto exchange = [&](std::string bytes, auto done) {
    if (!bytes.empty() && bytes.back() == '\n') bytes.pop_back();
    if (!bytes.empty()) {
      EXPECT_TRUE(serial.send_line(bytes));
    }
    for (auto end = std::chrono::steady_clock::now() + std::chrono::seconds(2);
         std::chrono::steady_clock::now() < end;) {
      mcu.write(vehicle.read());
      vehicle.write(mcu.read());
      for (const auto& l : serial.poll_lines()) link.receive(l + "\n", mcu.t());
      link.receive("", mcu.t());
      if (done()) return true;
      std::this_thread::yield();
    }
    return false;
  };
  // The start-up banner first: commands waiting when an unasked [VER:] arrives are given up (the
  // MCU restarted under them), so the service listens before it sends.
  ASSERT_TRUE(exchange("", [&] { return link.firmware_version().has_value(); }));
  for (int k = 0; k < 10; ++k) {
    ASSERT_TRUE(exchange(link.motion({0, 80, 0}, mcu.t()), [&] { return link.pending() == 0; }));
    mcu.tick();
  }
  EXPECT_TRUE(link.link_ok(mcu.t()));
  ASSERT_TRUE(exchange(link.status_request(mcu.t()), [&] { return link.telemetry().has_value(); }));
  EXPECT_EQ(link.telemetry()->report.state, FirmwareState::kRun);
  ASSERT_TRUE(exchange(link.estop(mcu.t()), [&] { return link.fault().has_value(); }));
  EXPECT_EQ(link.fault()->kind, LinkFaultKind::kAlarm);
  EXPECT_TRUE(link.fault()->requested);
  EXPECT_EQ(link.counters().acked, 10u);
  EXPECT_EQ(link.counters().garbage + link.counters().unmatched, 0u);
}

// The motion line the link sends is one the firmware's own parser accepts, with the values
// clamped to the parser's ranges (independent expectation: the clamp of the input).
TEST(VehicleCommands, MotionLinesParseInTheFirmwareCore) {
  for (const Twist2 t : {Twist2{100, 0, 0}, Twist2{-12.34, 56.7, -0.5}, Twist2{9999, -9999, 500}}) {
    const std::string line = io::velocity_line(t);
    ASSERT_NE(line.find('*'), std::string::npos);
    mecanum_fw::Command c;
    ASSERT_EQ(mecanum_fw::parse_line(line.data(), static_cast<uint8_t>(line.size()), c), 0) << line;
    EXPECT_EQ(c.type, mecanum_fw::CommandType::kVelocity);
    EXPECT_NEAR(c.a, std::clamp(t.vx, -5000.0, 5000.0), 0.051) << line;
    EXPECT_NEAR(c.b, std::clamp(t.vy, -5000.0, 5000.0), 0.051);
    EXPECT_NEAR(c.c, std::clamp(t.omega, -100.0, 100.0), 1e-4);
  }
  EXPECT_EQ(io::velocity_line({100, 0, 0}), "V 100.0 0.0 0.0000*69");
}

// ---------------------------------------------------------------------------------------------
// The simulated sonar bus: the firmware core's driver against the bus slaves, byte by byte

namespace {

struct SonarRig {
  sim::VehicleModel vehicle{sim::VehicleModelConfig{}, nullptr, Pose2{0, 0, 0}};
  std::vector<std::pair<std::uint8_t, double>> pings;  // (address, t) of every echo query

  /// Runs `seconds`, asking for a report every `every` s; returns the parsed reports with
  /// the time they were asked.
  std::vector<std::pair<double, io::StatusReport>> run(double seconds, double every = 0.01) {
    std::vector<std::pair<double, io::StatusReport>> out;
    std::string pending;
    const int steps = static_cast<int>(std::lround(seconds * 1000));
    const int ask = static_cast<int>(std::lround(every * 1000));
    for (int k = 1; k <= steps; ++k) {
      vehicle.step();
      if (k % ask == 0) vehicle.receive('?');
      pending += vehicle.take_output();
      for (std::size_t nl; (nl = pending.find('\n')) != std::string::npos;) {
        std::string line = pending.substr(0, nl);
        pending.erase(0, nl + 1);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        const io::Reply r = io::parse_reply(line);
        if (r.kind == ReplyKind::kStatus) out.emplace_back(vehicle.time(), r.status);
      }
    }
    return out;
  }
};

}  // namespace

TEST(SimSonarBus, RangesReachTheHostWithTheirAge) {
  SonarRig rig;
  rig.vehicle.set_sonar_echo([&](std::uint8_t a, double t) -> std::optional<double> {
    rig.pings.emplace_back(a, t);
    if (a == 0x13) return std::nullopt;        // nothing in its cone
    return 400.0 + 1000.0 * (a - 0x11) + 3.0;  // 403, 1403, _, 3403 mm
  });
  const auto reports = rig.run(3.0);
  ASSERT_GT(reports.size(), 250u);
  // Round robin at >= 35 ms between pings (cross-talk), in address order.
  ASSERT_GT(rig.pings.size(), 50u);
  for (std::size_t k = 1; k < rig.pings.size(); ++k) {
    EXPECT_GE(rig.pings[k].second - rig.pings[k - 1].second, 0.035 - 1e-9) << k;
    EXPECT_EQ(rig.pings[k].first, 0x11 + k % 4) << k;
  }
  const auto& last = reports.back().second;
  ASSERT_TRUE(last.has_sonar);
  using K = io::SonarReading::Kind;
  EXPECT_EQ(last.sonar[0].kind, K::kRange);
  EXPECT_DOUBLE_EQ(last.sonar[0].range_mm, 400.0);  // the sensor measures whole cm
  EXPECT_DOUBLE_EQ(last.sonar[1].range_mm, 1400.0);
  EXPECT_EQ(last.sonar[2].kind, K::kNoEcho);
  EXPECT_EQ(last.sonar[3].kind, K::kRange);
  EXPECT_DOUBLE_EQ(last.sonar[3].range_mm, 3400.0);
  // Age progression: report time minus age is always the time of one of that sensor's pings
  // (the firmware dates a reading by the start of its trigger frame; the sensor measures once
  // it has heard the frame, 6 bytes at 19200 baud = 3.1 ms later; +-1 ms of the firmware's
  // clock), and never older than a round plus its own cycle.
  for (const auto& [t, rep] : reports) {
    if (t < 0.5) continue;
    for (int i = 0; i < 4; ++i) {
      const double taken = t - rep.sonar[i].age_s;
      const bool matches = std::any_of(rig.pings.begin(), rig.pings.end(), [&](const auto& p) {
        return p.first == 0x11 + i && std::abs(p.second - taken - 60.0 / 19200) <= 0.0011;
      });
      EXPECT_TRUE(matches) << "sensor " << i << " at t " << t << " age " << rep.sonar[i].age_s;
      EXPECT_LE(rep.sonar[i].age_s, 0.25) << t;
      EXPECT_GE(rep.sonar[i].age_s, 0.035) << t;  // a reading is reported after its getDist
    }
  }
}

TEST(SimSonarBus, ABrokenSensorTurnsDeadAndTheOthersGoOn) {
  SonarRig rig;
  double broken_from = 1e9;
  rig.vehicle.set_sonar_echo([&](std::uint8_t a, double t) -> std::optional<double> {
    rig.pings.emplace_back(a, t);
    if (a == 0x12 && t >= broken_from) return std::nan("");
    return 800.0;
  });
  auto reports = rig.run(1.0);
  ASSERT_EQ(reports.back().second.sonar[1].kind, io::SonarReading::Kind::kRange);
  broken_from = rig.vehicle.time();
  reports = rig.run(2.0);
  // Dead within three missed rounds (3 x ~0.2 s), and reported so from then on.
  double dead_at = -1;
  for (const auto& [t, rep] : reports) {
    const bool dead = rep.sonar[1].kind == io::SonarReading::Kind::kDead;
    if (dead && dead_at < 0) dead_at = t;
    if (dead_at >= 0) {
      EXPECT_TRUE(dead) << t;
      EXPECT_GE(rep.sonar[1].age_s, t - broken_from - 0.25);  // since its last good reading
    }
    for (int i : {0, 2, 3}) EXPECT_EQ(rep.sonar[i].kind, io::SonarReading::Kind::kRange) << t;
  }
  ASSERT_GE(dead_at, 0.0);
  EXPECT_LE(dead_at - broken_from, 0.75);
  // Skipped, then re-probed about every 2 s: far fewer pings than the live ones.
  const auto count = [&](std::uint8_t a, double from) {
    return std::count_if(rig.pings.begin(), rig.pings.end(),
                         [&](const auto& p) { return p.first == a && p.second >= from; });
  };
  EXPECT_LE(count(0x12, dead_at), 2);
  EXPECT_GE(count(0x11, dead_at), 5);
}

TEST(SimSonarBus, WithoutAnEchoNobodyAnswers) {
  SonarRig rig;
  const auto reports = rig.run(1.0);
  ASSERT_FALSE(reports.empty());
  for (const auto& s : reports.back().second.sonar) {
    EXPECT_EQ(s.kind, io::SonarReading::Kind::kDead);
    EXPECT_DOUBLE_EQ(s.age_s, 65.535);
  }
}
