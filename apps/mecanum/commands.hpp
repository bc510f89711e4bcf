#pragma once
// Each subcommand registers its options on the CLI11 app and returns the
// function that runs it once parsing succeeded (returns the exit code).

#include <functional>

namespace CLI {
class App;
}

namespace mecanum::cli {

struct Command {
  CLI::App* app;
  std::function<int()> run;
};

Command add_traj(CLI::App& parent);
Command add_plan(CLI::App& parent);
Command add_kinematics(CLI::App& parent);
Command add_legacy(CLI::App& parent);
Command add_demo(CLI::App& parent);
Command add_sim_world(CLI::App& parent);
Command add_tracker(CLI::App& parent);
Command add_sim(CLI::App& parent);
Command add_run(CLI::App& parent);
Command add_serve(CLI::App& parent);
Command add_fleet_sim(CLI::App& parent);
Command add_identify(CLI::App& parent);

}  // namespace mecanum::cli
