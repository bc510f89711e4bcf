// libFuzzer target: arbitrary bytes as a scene file (YAML). Must never crash,
// throw or take long (bounded by the scene limits, checked before the work),
// and what it accepts must keep the documented invariants.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "planning/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const auto scene = mecanum::parse_scene(text, "fuzz");
  if (!scene) {
    if (scene.error().empty()) std::abort();  // a refusal always says why
    return 0;
  }
  const auto& s = *scene;
  if (!(s.workspace.xmin < s.workspace.xmax) || !(s.workspace.ymin < s.workspace.ymax))
    std::abort();
  if (s.obstacles.size() > mecanum::kMaxObstacles) std::abort();
  if (!(s.vehicle_radius >= 0) || !(s.safety_margin >= 0)) std::abort();
  for (const auto& o : s.obstacles) {
    if (const auto* p = std::get_if<mecanum::PolygonObstacle>(&o)) {
      if (p->points.size() < 3 || p->points.size() > mecanum::kMaxPolygonPoints) std::abort();
    }
  }
  return 0;
}
