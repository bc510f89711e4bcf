#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>

#include "protocol.h"

using namespace mecanum_fw;

namespace {
uint8_t parse(const std::string& s, Command& c) {
  return parse_line(s.data(), static_cast<uint8_t>(s.size()), c);
}
std::string with_checksum(const std::string& s) {
  char buf[4];
  std::snprintf(buf, sizeof buf, "%02X", line_checksum(s.data(), static_cast<uint8_t>(s.size())));
  return s + "*" + buf;
}
}  // namespace

TEST(FwProtocol, LegacyLineOfTheThesis) {
  Command c;
  ASSERT_EQ(parse("200:1.5708:0.0000", c), 0);
  EXPECT_EQ(c.type, CommandType::kLegacy);
  EXPECT_FLOAT_EQ(c.a, 200);
  EXPECT_FLOAT_EQ(c.b, 1.5708f);
  EXPECT_FLOAT_EQ(c.c, 0);
  ASSERT_EQ(parse("0:0:-1.25\r", c), 0);
  EXPECT_FLOAT_EQ(c.c, -1.25f);
  ASSERT_EQ(parse(" 255 : 3.1416 : 0.5 ", c), 0);
}

TEST(FwProtocol, ExtendedCommands) {
  Command c;
  ASSERT_EQ(parse("V 120.5 -30 0.25", c), 0);
  EXPECT_EQ(c.type, CommandType::kVelocity);
  EXPECT_FLOAT_EQ(c.a, 120.5f);
  EXPECT_FLOAT_EQ(c.b, -30);
  EXPECT_FLOAT_EQ(c.c, 0.25f);
  EXPECT_EQ((parse("S", c), c.type), CommandType::kStop);
  EXPECT_EQ((parse("$X", c), c.type), CommandType::kUnlock);
  EXPECT_EQ((parse("$$", c), c.type), CommandType::kListSettings);
  EXPECT_EQ((parse("$I", c), c.type), CommandType::kVersion);
  EXPECT_EQ((parse("$RST", c), c.type), CommandType::kDefaults);
  EXPECT_EQ((parse("?", c), c.type), CommandType::kStatus);
  ASSERT_EQ(parse("$10=750", c), 0);
  EXPECT_EQ(c.type, CommandType::kSetSetting);
  EXPECT_EQ(c.setting, 10);
  EXPECT_FLOAT_EQ(c.a, 750);
  EXPECT_EQ((parse("", c), c.type), CommandType::kNone);
}

TEST(FwProtocol, ChecksumIsOptionalAndChecked) {
  Command c;
  const std::string line = with_checksum("V 100 0 0");
  ASSERT_EQ(parse(line, c), 0) << line;
  EXPECT_FLOAT_EQ(c.a, 100);
  std::string bad = line;
  bad[2] = '2';  // corrupt one digit: the checksum no longer matches
  EXPECT_EQ(parse(bad, c), kErrChecksum);
  EXPECT_EQ(parse("V 100 0 0*", c), kErrChecksum);
  EXPECT_EQ(parse("V 100 0 0*G1", c), kErrChecksum);
  EXPECT_EQ(parse(with_checksum("200:1.5708:0"), c), 0);
  EXPECT_EQ(parse("V 100 0 0*47", c), 0);  // the example in docs/protocol.md
}

TEST(FwProtocol, EveryErrorCode) {
  Command c;
  EXPECT_EQ(parse("Q 1 2 3", c), kErrUnknownCommand);
  EXPECT_EQ(parse("$Z", c), kErrUnknownCommand);
  EXPECT_EQ(parse("200:1.5", c), kErrBadNumber);
  EXPECT_EQ(parse("200:1.5:0:1", c), kErrBadNumber);
  EXPECT_EQ(parse("200:x:0", c), kErrBadNumber);
  EXPECT_EQ(parse("20.5:1:0", c), kErrBadNumber);  // SPEED is whole mm/s
  EXPECT_EQ(parse("V 1 2", c), kErrBadNumber);
  EXPECT_EQ(parse("V 1 2 3 4", c), kErrBadNumber);
  EXPECT_EQ(parse("V 1e3 0 0", c), kErrBadNumber);
  EXPECT_EQ(parse("V 1234567890 0 0", c), kErrBadNumber);
  EXPECT_EQ(parse("$5", c), kErrBadNumber);
  EXPECT_EQ(parse("$5=abc", c), kErrBadNumber);
  EXPECT_EQ(parse("256:0:0", c), kErrOutOfRange);
  EXPECT_EQ(parse("-1:0:0", c), kErrOutOfRange);
  EXPECT_EQ(parse("V 6000 0 0", c), kErrOutOfRange);
  EXPECT_EQ(parse("V 0 0 101", c), kErrOutOfRange);
  EXPECT_EQ(parse("S 1", c), kErrUnknownCommand);
}

TEST(FwProtocol, NumberFormatting) {
  char buf[16];
  format_number(buf, 3.14159f, 3);
  EXPECT_STREQ(buf, "3.142");
  format_number(buf, -0.05f, 1);
  EXPECT_STREQ(buf, "-0.1");
  format_number(buf, 250, 0);
  EXPECT_STREQ(buf, "250");
  format_number(buf, 0.0f / 0.0f, 2);
  EXPECT_STREQ(buf, "nan");
  // Round trip through the parser.
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-5000, 5000);
  for (int i = 0; i < 2000; ++i) {
    const float v = u(rng);
    format_number(buf, v, 3);
    const char* p = buf;
    float back = 0;
    ASSERT_TRUE(parse_number(p, buf + std::strlen(buf), back)) << buf;
    ASSERT_NEAR(back, v, 1e-3f + 1e-6f * std::abs(v)) << buf;
  }
}

TEST(FwProtocol, RandomGarbageNeverCrashesAndRarelyParses) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> len(0, 63), byte(0, 255);
  int accepted_motion = 0;
  for (int i = 0; i < 200000; ++i) {
    char line[64];
    const int n = len(rng);
    for (int k = 0; k < n; ++k) line[k] = static_cast<char>(byte(rng));
    Command c;
    const uint8_t err = parse_line(line, static_cast<uint8_t>(n), c);
    ASSERT_LE(err, kErrBadCharacter);
    if (err == 0 && (c.type == CommandType::kLegacy || c.type == CommandType::kVelocity)) {
      ++accepted_motion;
      ASSERT_TRUE(c.a == c.a && c.b == c.b && c.c == c.c);  // never NaN
    }
  }
  EXPECT_LT(accepted_motion, 50);  // random bytes are almost never a valid motion command
}
