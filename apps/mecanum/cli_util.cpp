#include "cli_util.hpp"

#include <charconv>
#include <cmath>
#include <ctime>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "sim/vehicle_firmware.hpp"

namespace mecanum::cli {

std::vector<double> parse_numbers(const std::string& text, std::size_t count,
                                  const std::string& what) {
  std::vector<double> out;
  std::size_t pos = 0;
  while (true) {
    const std::size_t comma = text.find(',', pos);
    std::string_view field(text.data() + pos,
                           (comma == std::string::npos ? text.size() : comma) - pos);
    while (!field.empty() && field.front() == ' ') field.remove_prefix(1);
    while (!field.empty() && field.back() == ' ') field.remove_suffix(1);
    if (!field.empty() && field.front() == '+') field.remove_prefix(1);
    double v = 0.0;
    const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), v);
    if (field.empty() || ec != std::errc{} || end != field.data() + field.size() ||
        !std::isfinite(v))
      throw UsageError(
          fmt::format("{}: '{}' is not a finite number (expected {} comma-separated values)", what,
                      std::string(field), count));
    out.push_back(v);
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  if (out.size() != count)
    throw UsageError(fmt::format("{}: expected {} comma-separated values, got {} in '{}'", what,
                                 count, out.size(), text));
  return out;
}

Pose2 parse_pose(const std::string& text, const std::string& what) {
  const auto v = parse_numbers(text, 3, what + " X,Y,PHI");
  return {v[0], v[1], v[2]};
}

Vec2 parse_point(const std::string& text, const std::string& what) {
  const auto v = parse_numbers(text, 2, what + " X,Y");
  return {v[0], v[1]};
}

Twist2 parse_twist(const std::string& text, const std::string& what) {
  const auto v = parse_numbers(text, 3, what + " VX,VY,OMEGA");
  return {v[0], v[1], v[2]};
}

std::string default_report_dir() {
  const std::time_t now = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", std::localtime(&now));
  return std::string("reports/") + buf;
}

void require_positive(double value, const std::string& what, bool allow_zero) {
  if (!std::isfinite(value) || value < 0.0 || (!allow_zero && value == 0.0))
    throw UsageError(fmt::format("{} must be a finite number {} 0 (got {})", what,
                                 allow_zero ? ">=" : ">", value));
}

void add_firmware_option(CLI::App& app, std::string& elf) {
  app.add_option("--firmware", elf,
                 "simulated vehicle runs this AVR firmware ELF in simavr (processor in the loop, "
                 "e.g. build/firmware/mecanum-fw.elf); default: the host-compiled core");
}

void require_firmware(const std::string& elf) {
  if (elf.empty()) return;
  if (auto ok = sim::check_avr_elf(elf); !ok) throw UsageError("--firmware: " + ok.error());
}

void add_no_sonars_option(CLI::App& app, bool& no_sonars) {
  app.add_flag("--no-sonars", no_sonars,
               "drive without the sonars (none wired): no protection against obstacles the "
               "scene does not hold");
}

void add_time_limit_option(CLI::App& app, double& limit) {
  app.add_option("--time-limit", limit,
                 "s a mission may run (paused time not counted) before it fails after a "
                 "controlled stop, exit 5; 0: no limit")
      ->capture_default_str();
}

void check_time_limit(double limit) {
  if (!(limit >= 0) || limit > 7 * 86400)
    throw UsageError("--time-limit: must be >= 0 (0: none) and <= 604800 s (a week)");
}

Result<Scene> load_session_scene(const std::string& path, bool no_sonars) {
  auto loaded = load_scene(path);
  if (!loaded || !no_sonars || loaded->sonars.empty()) return loaded;
  Scene scene = std::move(loaded).take();
  scene.sonars.clear();
  fmt::print(stderr,
             "--no-sonars: obstacle protection is OFF; only the scene's obstacles are avoided\n");
  return Result<Scene>::ok(std::move(scene));
}

}  // namespace mecanum::cli
