// libFuzzer target: arbitrary bytes as one line from the vehicle. Must never
// crash or throw; every number in a parsed reply is finite, and the text kept
// for logs is printable ASCII.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "io/vehicle_reply.hpp"

namespace {
void check_printable(std::string_view s) {
  for (char c : s)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  using namespace mecanum::io;
  const Reply r = parse_reply(line);
  check_printable(printable(line));
  // Cut after max characters; the last escape (\xNN) may cross max by 3, then "...".
  if (printable(line, 20).size() > 20 + 3 + 3) std::abort();
  if (r.kind == ReplyKind::kGarbage) check_printable(r.text);
  if (r.kind == ReplyKind::kSetting && !std::isfinite(r.value)) std::abort();
  if (r.kind == ReplyKind::kStatus) {
    const auto& s = r.status;
    if (!std::isfinite(s.ramped.vx) || !std::isfinite(s.ramped.vy) ||
        !std::isfinite(s.ramped.omega))
      std::abort();
    for (double w : s.wheel_speed)
      if (!std::isfinite(w)) std::abort();
    if (!std::isfinite(s.odometry.x) || !std::isfinite(s.odometry.y) ||
        !std::isfinite(s.odometry.phi))
      std::abort();
  }
  return 0;
}
