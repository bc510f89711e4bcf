#include "io/vehicle_reply.hpp"

#include <charconv>
#include <cmath>

#include "protocol.h"

namespace mecanum::io {
namespace {

bool is_digit(char c) {
  return c >= '0' && c <= '9';
}
bool is_alnum(char c) {
  return is_digit(c) || (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z');
}
bool all_printable(std::string_view s) {
  for (char c : s)
    if (c < 0x20 || c > 0x7E) return false;
  return true;
}

/// Exactly the firmware's number format (format_number): [-]digits[.digits], at most 10 digits
/// before the point (it prints "nan" beyond 1e9) and 6 after. No exponent, no "nan", no '+'.
bool strict_number(std::string_view s, double& out) {
  std::size_t i = 0;
  if (i < s.size() && s[i] == '-') ++i;
  const std::size_t whole_begin = i;
  while (i < s.size() && is_digit(s[i])) ++i;
  const std::size_t whole = i - whole_begin;
  if (whole == 0 || whole > 10) return false;
  if (i < s.size() && s[i] == '.') {
    const std::size_t frac_begin = ++i;
    while (i < s.size() && is_digit(s[i])) ++i;
    if (i == frac_begin || i - frac_begin > 6) return false;
  }
  if (i != s.size()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(out);
}

/// 1..3 digits, 0..255 (the firmware's codes and setting numbers are uint8).
bool small_int(std::string_view s, int& out) {
  if (s.empty() || s.size() > 3) return false;
  int v = 0;
  for (char c : s) {
    if (!is_digit(c)) return false;
    v = v * 10 + (c - '0');
  }
  if (v > 255) return false;
  out = v;
  return true;
}

/// Exactly N comma-separated strict numbers.
template <std::size_t N>
bool number_list(std::string_view s, std::array<double, N>& out) {
  for (std::size_t i = 0; i < N; ++i) {
    const std::size_t comma = s.find(',');
    const bool last = i + 1 == N;
    if (last != (comma == std::string_view::npos)) return false;
    if (!strict_number(s.substr(0, comma), out[i])) return false;
    if (!last) s.remove_prefix(comma + 1);
  }
  return true;
}

/// Exactly N comma-separated plain integers in [lo, hi] (no sign but '-', no leading zeros).
template <std::size_t N>
bool int_list(std::string_view s, long lo, long hi, std::array<long, N>& out) {
  for (std::size_t i = 0; i < N; ++i) {
    const std::size_t comma = s.find(',');
    const bool last = i + 1 == N;
    if (last != (comma == std::string_view::npos)) return false;
    const std::string_view item = s.substr(0, comma);
    const std::size_t digits = item.size() - (item.starts_with('-') ? 1 : 0);
    if (digits == 0 || digits > 6 || (digits > 1 && item[item.size() - digits] == '0'))
      return false;
    const auto r = std::from_chars(item.data(), item.data() + item.size(), out[i]);
    if (r.ec != std::errc() || r.ptr != item.data() + item.size()) return false;
    if (out[i] < lo || out[i] > hi || (out[i] == 0 && item[0] == '-')) return false;
    if (!last) s.remove_prefix(comma + 1);
  }
  return true;
}

bool parse_state(std::string_view s, FirmwareState& out) {
  if (s == "Idle") return out = FirmwareState::kIdle, true;
  if (s == "Run") return out = FirmwareState::kRun, true;
  if (s == "Timeout") return out = FirmwareState::kTimeout, true;
  if (s == "Alarm") return out = FirmwareState::kAlarm, true;
  return false;  // a state this host cannot mirror is not a report it can trust
}

bool parse_status(std::string_view body, StatusReport& r) {
  std::size_t bar = body.find('|');
  if (!parse_state(body.substr(0, bar), r.state)) return false;
  bool seen_v = false, seen_w = false, seen_c = false, seen_o = false, seen_u = false,
       seen_ua = false;
  while (bar != std::string_view::npos) {
    body = body.substr(bar + 1);
    bar = body.find('|');
    const std::string_view field = body.substr(0, bar);
    const std::size_t colon = field.find(':');
    if (colon == std::string_view::npos || colon == 0 || colon > 8) return false;
    const std::string_view name = field.substr(0, colon), value = field.substr(colon + 1);
    for (char c : name)
      if (!is_alnum(c)) return false;
    if (value.find_first_of("<>") != std::string_view::npos) return false;
    auto once = [](bool& seen) { return !std::exchange(seen, true); };
    if (name == "V") {
      std::array<double, 3> v{};
      if (!once(seen_v) || !number_list(value, v)) return false;
      r.ramped = {v[0], v[1], v[2]};
    } else if (name == "W") {
      if (!once(seen_w) || !number_list(value, r.wheel_speed)) return false;
    } else if (name == "C") {
      std::array<double, 4> c{};
      if (!once(seen_c) || !number_list(value, c)) return false;
      for (std::size_t i = 0; i < 4; ++i) {
        if (c[i] != std::floor(c[i])) return false;  // counts are whole numbers
        r.counts[i] = static_cast<std::int64_t>(c[i]);
      }
    } else if (name == "O") {
      std::array<double, 3> o{};
      if (!once(seen_o) || !number_list(value, o)) return false;
      r.odometry = {o[0], o[1], o[2]};
    } else if (name == "U") {
      // -1 dead, 0 no echo, else mm; the firmware measures whole cm below 10 m.
      std::array<long, 4> d{};
      if (!once(seen_u) || !int_list(value, -1, 9990, d)) return false;
      for (std::size_t i = 0; i < 4; ++i) {
        auto& reading = r.sonar[i];
        reading.kind = d[i] < 0    ? SonarReading::Kind::kDead
                       : d[i] == 0 ? SonarReading::Kind::kNoEcho
                                   : SonarReading::Kind::kRange;
        reading.range_mm = d[i] > 0 ? static_cast<double>(d[i]) : 0.0;
      }
    } else if (name == "UA") {
      std::array<long, 4> a{};
      if (!once(seen_ua) || !int_list(value, 0, 65535, a)) return false;
      for (std::size_t i = 0; i < 4; ++i) r.sonar[i].age_s = static_cast<double>(a[i]) * 1e-3;
    } else {
      // A field a newer firmware added (overruns, a reset reason): tolerated, kept for the log.
      if (r.extra.size() >= 8) return false;
      r.extra.emplace_back(std::string(name), std::string(value));
    }
  }
  if (seen_u != seen_ua) return false;  // a range without its age (or the reverse) is damaged
  r.has_sonar = seen_u;
  return seen_v && seen_w && seen_c && seen_o;
}

bool bracketed(std::string_view line, std::string_view tag, std::string& text) {
  if (line.size() < tag.size() + 1 || line.substr(0, tag.size()) != tag || line.back() != ']')
    return false;
  const std::string_view inner = line.substr(tag.size(), line.size() - tag.size() - 1);
  if (inner.find(']') != std::string_view::npos) return false;
  text = std::string(inner);
  return true;
}

Reply garbage(std::string_view line) {
  Reply r;
  r.kind = ReplyKind::kGarbage;
  r.text = printable(line);
  return r;
}

}  // namespace

Reply parse_reply(std::string_view line) {
  if (line.empty() || !all_printable(line)) return garbage(line);
  Reply r;
  if (line == "ok") {
    r.kind = ReplyKind::kOk;
    return r;
  }
  if (line.substr(0, 6) == "error:" && small_int(line.substr(6), r.code)) {
    r.kind = ReplyKind::kError;
    return r;
  }
  if (line.substr(0, 6) == "ALARM:" && small_int(line.substr(6), r.code)) {
    r.kind = ReplyKind::kAlarm;
    return r;
  }
  if (bracketed(line, "[MSG:", r.text)) {
    r.kind = ReplyKind::kMessage;
    return r;
  }
  if (bracketed(line, "[VER:", r.text)) {
    r.kind = ReplyKind::kVersion;
    return r;
  }
  if (line.size() >= 2 && line.front() == '<' && line.back() == '>' &&
      parse_status(line.substr(1, line.size() - 2), r.status)) {
    r.kind = ReplyKind::kStatus;
    return r;
  }
  if (line.front() == '$') {
    const std::size_t eq = line.find('=');
    if (eq != std::string_view::npos && small_int(line.substr(1, eq - 1), r.setting) &&
        strict_number(line.substr(eq + 1), r.value)) {
      r.kind = ReplyKind::kSetting;
      return r;
    }
    r.setting = -1;
  }
  return garbage(line);
}

std::string_view error_meaning(int code) {
  // Keyed by the firmware's own enum, so a renumbering there breaks this switch, not the log.
  switch (code) {
    case mecanum_fw::kErrUnknownCommand:
      return "unknown command";
    case mecanum_fw::kErrBadNumber:
      return "bad number, missing or extra field";
    case mecanum_fw::kErrOutOfRange:
      return "value out of range";
    case mecanum_fw::kErrLineTooLong:
      return "line longer than 63 characters";
    case mecanum_fw::kErrChecksum:
      return "checksum mismatch";
    case mecanum_fw::kErrAlarm:
      return "alarm latched: motion refused";
    case mecanum_fw::kErrUnknownSetting:
      return "unknown setting number";
    case mecanum_fw::kErrSettingRejected:
      return "setting value rejected";
    case mecanum_fw::kErrBadCharacter:
      return "a byte outside printable ASCII: radio noise";
    default:
      return "unknown error code";
  }
}

std::string_view state_name(FirmwareState s) {
  switch (s) {
    case FirmwareState::kIdle:
      return "Idle";
    case FirmwareState::kRun:
      return "Run";
    case FirmwareState::kTimeout:
      return "Timeout";
    case FirmwareState::kAlarm:
      return "Alarm";
    case FirmwareState::kUnknown:
      break;
  }
  return "unknown";
}

std::string printable(std::string_view line, std::size_t max) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (char ch : line) {
    if (out.size() >= max) {
      out += "...";
      break;
    }
    const auto c = static_cast<unsigned char>(ch);
    if (c >= 0x20 && c <= 0x7E && c != '\\') {
      out += ch;
    } else {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 0xF];
    }
  }
  return out;
}

}  // namespace mecanum::io
