// libFuzzer target: arbitrary tracker answers (the first byte picks the HTTP
// status, the rest is the body). Must never crash or throw; a pose it accepts
// is finite and within the documented bounds, and messages stay short.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "io/tracker_answer.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  static const int kStatus[4] = {200, 404, 500, 200};
  const int status = kStatus[data[0] % 4];
  const std::string body(reinterpret_cast<const char*>(data + 1), size - 1);
  using mecanum::io::TrackerClient;
  const auto j = mecanum::io::tracker_json_answer("/data?body=95", status, body);
  if (!j) {
    if (j.error().empty() || j.error().size() > 400) std::abort();
    if (status == 200 && j.kind() != mecanum::io::TrackerError::kGarbage) std::abort();
    return 0;
  }
  if (status != 200) std::abort();  // only a 200 carries a value
  const auto b = mecanum::io::tracker_body_from_json("/data?body=95", *j, 95.0);
  if (!b) {
    if (b.kind() != mecanum::io::TrackerError::kGarbage || b.error().size() > 400) std::abort();
    return 0;
  }
  const auto& p = b->pose;
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.phi)) std::abort();
  if (std::abs(p.x) > TrackerClient::kMaxCoordinate ||
      std::abs(p.y) > TrackerClient::kMaxCoordinate)
    std::abort();
  return 0;
}
