// libFuzzer target: arbitrary bytes into the firmware core, interleaved with
// control ticks. Checks the invariants that must survive any radio garbage:
// no crash or UB (ASan/UBSan), PWM within limits, and nothing moves unless a
// line that parsed as a motion command was accepted.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "vehicle_core.h"

namespace {
struct NullSink : mecanum_fw::Sink {
  std::string last;
  void write(const char* s) override {
    last += s;
    if (last.size() > 4096) last.clear();
  }
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  mecanum_fw::Settings s;
  mecanum_fw::settings_defaults(s);
  mecanum_fw::VehicleCore core;
  core.begin(s, 0);
  NullSink out;
  int32_t counts[4] = {0, 0, 0, 0};
  int16_t pwm[4];
  uint32_t now = 0;
  bool accepted_motion = false;
  for (size_t i = 0; i < size; ++i) {
    out.last.clear();
    core.receive(static_cast<char>(data[i]), now);
    while (core.poll(now, out)) {
    }
    if (out.last.find("ok") != std::string::npos && core.state() == mecanum_fw::State::kRun)
      accepted_motion = true;
    if (i % 7 == 0) {
      now += mecanum_fw::kTickMs;
      counts[i % 4] += static_cast<int8_t>(data[i]);  // arbitrary encoder motion
      core.tick(now, counts, pwm);
      while (core.poll(now, out)) {
      }
      if (core.state() == mecanum_fw::State::kRun) accepted_motion = true;
      for (int k = 0; k < 4; ++k) {
        if (pwm[k] > 255 || pwm[k] < -255) std::abort();
        if (!accepted_motion && pwm[k] != 0) std::abort();  // garbage must never move the vehicle
      }
    }
  }
  return 0;
}
