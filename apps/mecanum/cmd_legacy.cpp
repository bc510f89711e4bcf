// mecanum legacy: body twist <-> the thesis line SPEED:RAD:OMEGA.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <memory>

#include "cli_util.hpp"
#include "commands.hpp"
#include "control/legacy_convention.hpp"

namespace mecanum::cli {
namespace {

struct LegacyOptions {
  std::string twist, line;
  bool thesis = false, mirror_lateral = false, mirror_rotation = false;
};

int run_legacy(const LegacyOptions& o) {
  LegacyConvention conv = o.thesis ? LegacyConvention::thesis() : LegacyConvention::vendor();
  conv.mirror_lateral ^= o.mirror_lateral;
  conv.mirror_rotation ^= o.mirror_rotation;
  if (o.twist.empty() == o.line.empty()) throw UsageError("give exactly one of --twist or --line");
  if (!o.twist.empty()) {
    fmt::print("{}\n", format_legacy_line(encode_legacy(conv, parse_twist(o.twist, "--twist"))));
    return 0;
  }
  const auto cmd = parse_legacy_line(o.line);
  if (!cmd) throw UsageError("--line: " + cmd.error());
  const Twist2 t = decode_legacy(conv, *cmd);
  fmt::print(
      "vx {:.3f} mm/s  vy {:.3f} mm/s  omega {:.4f} rad/s (vehicle frame: x forward, y left)\n",
      t.vx, t.vy, t.omega);
  return 0;
}

}  // namespace

Command add_legacy(CLI::App& parent) {
  auto o = std::make_shared<LegacyOptions>();
  auto* app = parent.add_subcommand(
      "legacy", "Convert between a body twist and the thesis line SPEED:RAD:OMEGA");
  app->add_option("--twist", o->twist, "body twist VX,VY,OMEGA to encode");
  app->add_option("--line", o->line, "legacy line to decode, e.g. 200:1.5708:0.0000");
  app->add_flag("--thesis", o->thesis, "the thesis host's convention (lateral axis mirrored)");
  app->add_flag("--mirror-lateral", o->mirror_lateral, "toggle the lateral mirror");
  app->add_flag("--mirror-rotation", o->mirror_rotation, "toggle the rotation mirror");
  return {app, [o] { return run_legacy(*o); }};
}

}  // namespace mecanum::cli
