// control_host: the control host's command. Subcommands: run (offline: a list of actions on
// the simulated robot) and serve (the planner's actions over the CAN link).
#include "control_host/run_command.hpp"
#include "control_host/serve_command.hpp"
#include "util/cli.hpp"

int main(int argc, char** argv) {
  CLI::App app{"", "control_host"};
  rig::cli::configure(app, "usage: control_host COMMAND [options]   (control_host COMMAND --help)\n", "");
  const std::vector<rig::cli::Subcommand> subcommands = {
      {"run", "execute a list of actions on the simulated robot", rig::control::run_command},
      {"serve", "execute the planner's actions over the CAN link on a robot process",
       rig::control::run_serve_command},
  };
  return rig::cli::dispatch(app, subcommands, argc, argv, 1);
}
