#pragma once
// Helpers shared by the subcommands: argument parsing with clear errors.

#include <stdexcept>
#include <string>
#include <vector>

#include "core/pose2.hpp"
#include "core/twist2.hpp"
#include "planning/scene.hpp"

namespace CLI {
class App;
}

namespace mecanum::cli {

/// Bad command-line input: main prints "mecanum <cmd>: <what>" and exits 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Parses "a,b,c,..." into exactly `count` finite numbers; `what` names the option.
std::vector<double> parse_numbers(const std::string& text, std::size_t count,
                                  const std::string& what);

Pose2 parse_pose(const std::string& text, const std::string& what);    ///< "X,Y,PHI"
Vec2 parse_point(const std::string& text, const std::string& what);    ///< "X,Y"
Twist2 parse_twist(const std::string& text, const std::string& what);  ///< "VX,VY,OMEGA"

/// reports/<local timestamp>, the default report directory.
std::string default_report_dir();

/// Throws UsageError unless value is finite and > 0 (or >= 0 with allow_zero).
void require_positive(double value, const std::string& what, bool allow_zero = false);

/// --firmware ELF of the simulated lab (processor in the loop: the real AVR binary in
/// simavr as the vehicle's firmware; without it the host-compiled core runs).
void add_firmware_option(CLI::App& app, std::string& elf);
/// Throws UsageError with the reason unless `elf` is empty or can be the AVR firmware.
void require_firmware(const std::string& elf);

/// --no-sonars: the vehicle has no sonars wired (the thesis' vehicle has its RS485 jumpers
/// on the Bluetooth socket; the AVR binary in simavr has no sonar bus yet). Without it, a
/// vehicle whose sensors all read dead stays blocked (fail safe).
void add_no_sonars_option(CLI::App& app, bool& no_sonars);

/// --time-limit S: s a mission may run before it fails after a controlled stop (exit 5);
/// 0: none. `limit` keeps its default when not given.
void add_time_limit_option(CLI::App& app, double& limit);
/// The --time-limit given: 0 (none) or within (0, 1 week]; else a UsageError.
void check_time_limit(double limit);
/// load_scene(), and with `no_sonars` the scene's sonars cleared (obstacle protection off,
/// said on stderr).
Result<Scene> load_session_scene(const std::string& path, bool no_sonars);

}  // namespace mecanum::cli
