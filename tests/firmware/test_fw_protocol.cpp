#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <random>
#include <regex>
#include <string>

#include "../sweep.hpp"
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

namespace {

/// The motion lines of docs/protocol.md written as regular expressions, independently of the
/// parser: a number is [+-] digits [. digits] (at least one digit, at most 9 before the point
/// and 12 in all, checked separately), fields separated by ':' (legacy) or blanks (V).
const std::regex kNumber(R"([+-]?([0-9]*)(\.([0-9]*))?)");
const std::string kNum = R"(([+-]?[0-9]*\.?[0-9]*))";
const std::regex kLegacyLine("[ \t]*" + kNum + "[ \t]*:[ \t]*" + kNum + "[ \t]*:[ \t]*" + kNum +
                             "[ \t]*\r?");
const std::regex kVelocityLine("[ \t]*[Vv][ \t]*" + kNum + "[ \t]+" + kNum + "[ \t]+" + kNum +
                               "[ \t]*\r?");

bool oracle_number(const std::string& s, float& out) {
  std::smatch m;
  if (!std::regex_match(s, m, kNumber)) return false;
  const std::size_t whole = m[1].length(), frac = m[3].length();
  if (whole + frac == 0 || whole > 9 || whole + frac > 12) return false;
  out = std::strtof(s.c_str(), nullptr);
  return true;
}

/// The oracle's verdict for a line without checksum: a motion command with these values, or not.
bool oracle_motion(const std::string& line, CommandType& type, float v[3]) {
  std::smatch m;
  const bool legacy = std::regex_match(line, m, kLegacyLine);
  if (!legacy && !std::regex_match(line, m, kVelocityLine)) return false;
  for (int i = 0; i < 3; ++i)
    if (!oracle_number(m[i + 1].str(), v[i])) return false;
  type = legacy ? CommandType::kLegacy : CommandType::kVelocity;
  if (legacy)
    return v[0] == std::floor(v[0]) && v[0] >= 0 && v[0] <= 255 && std::abs(v[1]) <= 100 &&
           std::abs(v[2]) <= 100;
  return std::abs(v[0]) <= 5000 && std::abs(v[1]) <= 5000 && std::abs(v[2]) <= 100;
}

}  // namespace

// Random lines, mostly over the motion lines' own alphabet (so that both verdicts occur often),
// some raw bytes: the parser accepts a motion command exactly when the grammar oracle does, with
// the same values (within float parsing), and never crashes on the rest.
TEST(FwProtocol, RandomLinesParseExactlyAsTheGrammarSays) {
  std::mt19937 rng(11);
  static const std::string kAlphabet =
      "0123456789012345678901234567890123456789::::....--++  \tVv\r";
  std::uniform_int_distribution<int> len(0, 30), byte(0, 255), raw(0, 9);
  std::uniform_int_distribution<std::size_t> pick(0, kAlphabet.size() - 1);
  int accepted = 0, refused = 0;
  std::uniform_int_distribution<int> digits(0, 11), mutations(0, 2);
  auto number = [&] {  // a random number string near the grammar: signs, points, many digits
    std::string n;
    n.push_back("+- 0"[raw(rng) % 4]);
    for (int k = digits(rng); k > 0; --k) n.push_back(kAlphabet[pick(rng) % 40]);
    if (raw(rng) < 5) {
      const auto at =
          static_cast<std::ptrdiff_t>(std::min(n.size(), std::size_t(1 + raw(rng) % 4)));
      n.insert(n.begin() + at, '.');
    }
    return n;
  };
  const int lines = mecanum::testing::sweep(100000);
  for (int i = 0; i < lines; ++i) {
    std::string line;
    const int kind = raw(rng);
    if (kind == 0) {  // raw bytes
      for (int k = len(rng); k > 0; --k) line += static_cast<char>(byte(rng));
    } else if (kind < 4) {  // the alphabet
      for (int k = len(rng); k > 0; --k) line += kAlphabet[pick(rng)];
    } else {  // a motion line, then a mutation or two
      const char sep = kind < 7 ? ':' : ' ';
      if (sep == ' ') line = "V ";
      for (int f = 0; f < 3; ++f) {
        if (f) line.push_back(sep);
        line += number();
      }
      for (int k = mutations(rng); k > 0; --k) {
        const auto at = static_cast<std::ptrdiff_t>(pick(rng) % (line.size() + 1));
        line.insert(line.begin() + at, kAlphabet[pick(rng)]);
      }
    }
    if (line.find('*') != std::string::npos) continue;  // checksums: their own tests
    Command c;
    const uint8_t err = parse(line, c);
    ASSERT_LE(err, kErrBadCharacter);
    CommandType want_type{};
    float want[3];
    const bool want_motion = oracle_motion(line, want_type, want);
    const bool got_motion =
        err == 0 && (c.type == CommandType::kLegacy || c.type == CommandType::kVelocity);
    ASSERT_EQ(got_motion, want_motion) << "'" << line << "' error " << int(err);
    if (!got_motion) {
      ++refused;
      continue;
    }
    ++accepted;
    ASSERT_EQ(c.type, want_type) << line;
    const float got[3] = {c.a, c.b, c.c};
    for (int k = 0; k < 3; ++k)  // the parser sums digits in float: a few ulps from strtof
      ASSERT_NEAR(got[k], want[k], 1e-5f * (1 + std::abs(want[k]))) << line;
  }
  EXPECT_GT(accepted, lines / 50);  // both verdicts occur thousands of times
  EXPECT_GT(refused, lines / 50);
}
