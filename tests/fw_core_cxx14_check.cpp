// Compiled with -std=c++14 -nostdinc++: fails to build if the firmware core
// starts to need the C++ standard library or a newer dialect.
#include "mecanum_kinematics.h"

float fw_core_cxx14_check() {
  mecanum_fw::MecanumGeometry<float> g = {150.f, 150.f, 600.f, {0, 1, 2, 3}, {1, 1, 1, 1}};
  float w[4];
  mecanum_fw::mecanum_inverse(g, 100.f, 0.f, 0.f, w);
  return w[0] * mecanum_fw::mecanum_saturation_scale(g, 1.f, 2.f, 3.f);
}
