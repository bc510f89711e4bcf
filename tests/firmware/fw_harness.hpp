#pragma once
// A host harness around the firmware core: a captured reply stream and a
// simple motor/encoder model (first-order wheels, PWM 255 = 654 mm/s, as the
// vendor's 8000 rpm clamp), so core tests exercise the closed wheel loop.

#include <cmath>
#include <string>

#include "vehicle_core.h"

namespace fwtest {

struct StringSink : mecanum_fw::Sink {
  std::string text;
  void write(const char* s) override { text += s; }
  std::string take() {
    std::string t;
    t.swap(text);
    return t;
  }
};

struct Bench {
  mecanum_fw::VehicleCore core;
  StringSink out;
  uint32_t now = 0;
  int16_t pwm[4] = {0, 0, 0, 0};
  double speed[4] = {0, 0, 0, 0};     // true wheel surface speeds (channel sense), mm/s
  double position[4] = {0, 0, 0, 0};  // counts, fractional
  int32_t counts[4] = {0, 0, 0, 0};
  bool blocked[4] = {false, false, false, false};
  double tau = 0.05, max_speed = 654.0;

  explicit Bench(const mecanum_fw::Settings* s = nullptr) {
    mecanum_fw::Settings def;
    mecanum_fw::settings_defaults(def);
    core.begin(s ? *s : def, now);
  }
  /// Bytes arriving at `now` (all at once), then the main loop's poll: replies
  /// are written, but a motion line takes effect only once the link is quiet.
  void send(const std::string& line) {
    for (char c : line) {
      if (!core.accepting()) flush();  // as the HAL: no byte while the reply queue is full
      core.receive(c, now);
    }
    flush();
  }
  void rx(char c) { send(std::string(1, c)); }
  void flush() {
    while (core.poll(now, out)) {
    }
  }
  /// Advances the world by one control tick (10 ms in 1 ms motor steps).
  void tick() {
    const auto& st = core.settings();
    const double counts_per_mm = st.counts_per_rev / (3.14159265358979 * st.wheel_diameter);
    for (int ms = 0; ms < mecanum_fw::kTickMs; ++ms) {
      for (int i = 0; i < 4; ++i) {
        const double target = blocked[i] ? 0.0 : pwm[i] / 255.0 * max_speed;
        speed[i] += (target - speed[i]) * (1.0 - std::exp(-0.001 / tau));
        if (blocked[i]) speed[i] = 0;
        position[i] += speed[i] * 0.001 * counts_per_mm;
        counts[i] = static_cast<int32_t>(std::floor(position[i]));
      }
      ++now;
      flush();  // the main loop polls between ticks
    }
    core.tick(now, counts, pwm);
    flush();
  }
  void run(double seconds) {
    for (int k = 0; k < static_cast<int>(std::lround(seconds * 100)); ++k) tick();
  }
  bool all_pwm_zero() const { return pwm[0] == 0 && pwm[1] == 0 && pwm[2] == 0 && pwm[3] == 0; }
};

}  // namespace fwtest
