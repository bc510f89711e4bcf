// mecanum demo: placeholder until the planner lands in this change set.
#include <CLI/CLI.hpp>

#include "commands.hpp"

namespace mecanum::cli {
Command add_demo(CLI::App& parent) {
  auto* app = parent.add_subcommand("demo", "Run the main job on the demo scene");
  return {app, [] { return 0; }};
}
}  // namespace mecanum::cli
