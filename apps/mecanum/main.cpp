// mecanum: one program, one subcommand per job (see README.md, "CLI").
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <vector>

#include "cli_util.hpp"
#include "commands.hpp"

int main(int argc, char** argv) {
  using namespace mecanum::cli;
  CLI::App app{"mecanum - motion control for omnidirectional (Mecanum) vehicles"};
  app.require_subcommand(1);
  std::vector<Command> commands{add_traj(app),    add_plan(app),      add_kinematics(app),
                                add_legacy(app),  add_demo(app),      add_sim_world(app),
                                add_tracker(app), add_sim(app),       add_run(app),
                                add_serve(app),   add_fleet_sim(app), add_identify(app)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "mecanum: %s\n(see mecanum --help)\n", e.what());
    return 2;
  }
  for (const auto& c : commands) {
    if (!c.app->parsed()) continue;
    try {
      return c.run();
    } catch (const UsageError& e) {
      std::fprintf(stderr, "mecanum %s: %s\n", c.app->get_name().c_str(), e.what());
      return 2;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "mecanum %s: internal error: %s\n", c.app->get_name().c_str(), e.what());
      return 1;
    }
  }
  return 2;
}
