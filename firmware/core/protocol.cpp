#include "protocol.h"

#include "flash_string.h"

namespace mecanum_fw {
namespace {

bool is_digit(char c) {
  return c >= '0' && c <= '9';
}
void skip_spaces(const char*& p, const char* end) {
  while (p < end && (*p == ' ' || *p == '\t')) ++p;
}
int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

/// n numbers separated by `sep` (' ': one or more blanks), nothing after. A
/// separator is required: "V 100-50 0" or "V 1.2.3 0" are not three numbers.
bool parse_fields(const char* p, const char* end, char sep, float* out, uint8_t n) {
  for (uint8_t i = 0; i < n; ++i) {
    const char* field = p;
    skip_spaces(p, end);
    if (i > 0 && sep == ' ' && p == field) return false;
    if (i > 0 && sep != ' ') {
      if (p >= end || *p != sep) return false;
      ++p;
      skip_spaces(p, end);
    }
    if (!parse_number(p, end, out[i])) return false;
  }
  skip_spaces(p, end);
  return p == end;
}

}  // namespace

bool parse_number(const char*& p, const char* end, float& out) {
  const char* q = p;
  bool neg = false;
  if (q < end && (*q == '+' || *q == '-')) neg = *q++ == '-';
  float v = 0;
  uint8_t digits = 0;
  while (q < end && is_digit(*q)) {
    if (++digits > 9) return false;  // beyond float precision: refuse rather than round silently
    v = v * 10 + static_cast<float>(*q++ - '0');
  }
  if (q < end && *q == '.') {
    ++q;
    float scale = 0.1f;
    while (q < end && is_digit(*q)) {
      if (++digits > 12) return false;
      v += scale * static_cast<float>(*q++ - '0');
      scale *= 0.1f;
    }
  }
  if (digits == 0) return false;
  out = neg ? -v : v;
  p = q;
  return true;
}

uint8_t format_fixed(char* buf, int32_t scaled, uint8_t decimals) {
  uint8_t n = 0;
  uint32_t u = static_cast<uint32_t>(scaled);
  if (scaled < 0) buf[n++] = '-', u = 0u - u;
  // Digits by subtracting powers of ten: a 32-bit division costs ~600 cycles
  // per digit on the AVR, this about 50.
  static const uint32_t kPow10[10] MFW_FLASH = {1,      10,      100,      1000,      10000,
                                                100000, 1000000, 10000000, 100000000, 1000000000};
  uint8_t place = decimals;  // highest digit printed: at least "0.000"
  while (place < 9 && u >= flash_u32(&kPow10[place + 1])) ++place;
  for (;;) {
    const uint32_t p = flash_u32(&kPow10[place]);
    char d = '0';
    while (u >= p) u -= p, ++d;
    buf[n++] = d;
    if (place == 0) break;
    if (place == decimals) buf[n++] = '.';
    --place;
  }
  buf[n] = 0;
  return n;
}

uint8_t format_number(char* buf, float v, uint8_t decimals) {
  static const float kScale[5] MFW_FLASH = {1.0f, 10.0f, 100.0f, 1000.0f, 10000.0f};
  float scale;
  flash_copy(&scale, &kScale[decimals], sizeof scale);
  const float x = v * scale;
  if (!(x < 2e9f && x > -2e9f)) {  // also NaN
    buf[0] = 'n', buf[1] = 'a', buf[2] = 'n', buf[3] = 0;
    return 3;
  }
  return format_fixed(buf, static_cast<int32_t>(x < 0 ? x - 0.5f : x + 0.5f), decimals);
}

uint8_t line_checksum(const char* s, uint8_t len) {
  uint8_t x = 0;
  for (uint8_t i = 0; i < len; ++i) x ^= static_cast<uint8_t>(s[i]);
  return x;
}

uint8_t parse_line(const char* line, uint8_t len, Command& out) {
  out.type = CommandType::kNone;
  out.a = out.b = out.c = 0;
  out.setting = 0;
  if (len > 0 && line[len - 1] == '\r') --len;
  // Optional checksum: "<payload>*HH".
  for (uint8_t i = 0; i < len; ++i) {
    if (line[i] != '*') continue;
    if (len - i != 3) return kErrChecksum;
    const int hi = hex_value(line[i + 1]), lo = hex_value(line[i + 2]);
    if (hi < 0 || lo < 0 || line_checksum(line, i) != static_cast<uint8_t>(hi * 16 + lo))
      return kErrChecksum;
    len = i;
    break;
  }
  const char* p = line;
  const char* end = line + len;
  skip_spaces(p, end);
  while (end > p && (end[-1] == ' ' || end[-1] == '\t')) --end;
  if (p == end) return 0;  // empty line

  const char c0 = *p;
  if (is_digit(c0) || c0 == '-' || c0 == '+' || c0 == '.') {
    // Legacy SPEED:RAD:OMEGA. SPEED must be a whole number 0..255.
    float f[3];
    if (!parse_fields(p, end, ':', f, 3)) return kErrBadNumber;
    if (f[0] != static_cast<float>(static_cast<int32_t>(f[0]))) return kErrBadNumber;
    if (f[0] < 0 || f[0] > kLegacyMaxSpeed || f[1] < -kLegacyMaxRad || f[1] > kLegacyMaxRad ||
        f[2] < -kMaxOmega || f[2] > kMaxOmega)
      return kErrOutOfRange;
    out.type = CommandType::kLegacy;
    out.a = f[0], out.b = f[1], out.c = f[2];
    return 0;
  }
  ++p;
  if (c0 == 'V' || c0 == 'v') {
    float f[3];
    if (!parse_fields(p, end, ' ', f, 3)) return kErrBadNumber;
    for (uint8_t i = 0; i < 2; ++i)
      if (f[i] < -kMaxLinear || f[i] > kMaxLinear) return kErrOutOfRange;
    if (f[2] < -kMaxOmega || f[2] > kMaxOmega) return kErrOutOfRange;
    out.type = CommandType::kVelocity;
    out.a = f[0], out.b = f[1], out.c = f[2];
    return 0;
  }
  if ((c0 == 'S' || c0 == 's') && p == end) return out.type = CommandType::kStop, 0;
  if (c0 == '?' && p == end) return out.type = CommandType::kStatus, 0;
  if (c0 != '$') return kErrUnknownCommand;
  const uint8_t rest = static_cast<uint8_t>(end - p);
  if (rest == 1 && (*p == 'X' || *p == 'x')) return out.type = CommandType::kUnlock, 0;
  if (rest == 1 && *p == '$') return out.type = CommandType::kListSettings, 0;
  if (rest == 1 && (*p == 'I' || *p == 'i')) return out.type = CommandType::kVersion, 0;
  if (rest == 3 && p[0] == 'R' && p[1] == 'S' && p[2] == 'T')
    return out.type = CommandType::kDefaults, 0;
  // $N=value
  uint8_t id = 0, digits = 0;
  while (p < end && is_digit(*p) && digits < 3)
    id = static_cast<uint8_t>(id * 10 + (*p++ - '0')), ++digits;
  if (digits == 0) return kErrUnknownCommand;
  if (p >= end || *p != '=') return kErrBadNumber;
  ++p;
  float value;
  if (!parse_number(p, end, value) || p != end) return kErrBadNumber;
  out.type = CommandType::kSetSetting;
  out.setting = id;
  out.a = value;
  return 0;
}

}  // namespace mecanum_fw
