// mecanum kinematics: wheel speeds for a body twist, or the twist for wheel speeds.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <memory>

#include "cli_util.hpp"
#include "commands.hpp"
#include "kinematics/mecanum.hpp"

namespace mecanum::cli {
namespace {

struct KinOptions {
  std::string twist, wheels;
  bool vendor = false;
  MecanumConfig cfg;
};

int run_kinematics(KinOptions o) {
  MecanumConfig cfg = o.vendor ? MecanumConfig::nexus_vendor() : MecanumConfig{};
  cfg.half_base = o.cfg.half_base;
  cfg.half_span = o.cfg.half_span;
  cfg.wheel_limit = o.cfg.wheel_limit;
  if (const auto e = cfg.validate(); !e.empty()) throw UsageError(e);
  if (o.twist.empty() == o.wheels.empty())
    throw UsageError("give exactly one of --twist or --wheels");
  static const char* kNames[] = {"front-left", "front-right", "rear-left", "rear-right"};
  if (!o.twist.empty()) {
    const Twist2 t = parse_twist(o.twist, "--twist");
    const double scale = saturation_scale(cfg, t);
    const auto w = inverse_kinematics(cfg, t);
    const auto ws = inverse_kinematics(cfg, t * scale);
    fmt::print("channel  wheel         speed mm/s   saturated mm/s   wheel rpm\n");
    for (std::size_t i = 0; i < 4; ++i) {
      fmt::print("  {}      {:<12} {:>10.2f}   {:>14.2f}   {:>9.2f}\n", i + 1, kNames[cfg.order[i]],
                 w[i], ws[i], wheel_angular_speed(cfg, ws[i]) * 60 / (2 * 3.14159265358979));
    }
    fmt::print("saturation factor {:.6f} (wheel limit {} mm/s)\n", scale, cfg.wheel_limit);
  } else {
    const auto v = parse_numbers(o.wheels, 4, "--wheels W1,W2,W3,W4");
    const Twist2 t = forward_kinematics(cfg, {v[0], v[1], v[2], v[3]});
    fmt::print(
        "vx {:.3f} mm/s  vy {:.3f} mm/s  omega {:.6f} rad/s (vehicle frame, least squares)\n", t.vx,
        t.vy, t.omega);
  }
  return 0;
}

}  // namespace

Command add_kinematics(CLI::App& parent) {
  auto o = std::make_shared<KinOptions>();
  auto* app =
      parent.add_subcommand("kinematics", "Mecanum inverse/forward kinematics with saturation");
  app->add_option("--twist", o->twist,
                  "body twist VX,VY,OMEGA (mm/s, mm/s, rad/s; x forward, y left)");
  app->add_option("--wheels", o->wheels, "channel surface speeds W1,W2,W3,W4 (mm/s)");
  app->add_flag("--vendor", o->vendor,
                "use the Nexus vendor wiring (UL, LL, LR, UR; right side mirrored)");
  app->add_option("--half-base", o->cfg.half_base, "la, mm")->capture_default_str();
  app->add_option("--half-span", o->cfg.half_span, "lb, mm")->capture_default_str();
  app->add_option("--wheel-limit", o->cfg.wheel_limit, "wheel surface speed limit, mm/s")
      ->capture_default_str();
  return {app, [o] { return run_kinematics(*o); }};
}

}  // namespace mecanum::cli
