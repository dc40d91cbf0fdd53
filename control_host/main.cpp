// control_host: the control host's command. Subcommands: serve (the planner's actions over
// the CAN link), learn-world (the planner's learning experiments on the arm process),
// mcu-config (the firmware's configuration sector) and
// run (offline: a list of actions on the simulated robot). `run` is the simulator harness, a separate binary (sim_harness/): this one carries no simulator.
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include "control_host/learn_world_command.hpp"
#include "control_host/mcu_config_command.hpp"
#include "control_host/serve_command.hpp"
#include "util/cli.hpp"

namespace {

// The harness binary beside this one (the build and an install put them together).
std::string harness_path() {
  std::string self(4096, '\0');
  const ssize_t n = readlink("/proc/self/exe", self.data(), self.size() - 1);
  if (n <= 0) return "control_host_run";  // then PATH decides
  self.resize(static_cast<std::size_t>(n));
  return self.substr(0, self.rfind('/') + 1) + "control_host_run";
}

// `control_host run ARGS`: replaces this process with `control_host_run ARGS`; returns
// only when that cannot start (status 1, with the reason).
int run_harness(const std::vector<std::string>& args) {
  const std::string path = harness_path();
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(path.c_str()));
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  execv(path.c_str(), argv.data());
  std::cerr << "control_host run: cannot start the simulator harness " << path << ": " << std::strerror(errno)
            << " (build the target control_host_run; it must sit beside control_host)\n";
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"", "control_host"};
  rig::cli::configure(app, "usage: control_host COMMAND [options]   (control_host COMMAND --help)\n", "");
  const std::vector<rig::cli::Subcommand> subcommands = {
      {"run", "execute a list of actions on the simulated robot (the harness control_host_run)", run_harness},
      {"serve", "execute the planner's actions over the CAN link on a robot process",
       rig::control::run_serve_command},
      {"learn-world", "execute the planner's learning experiments over the CAN link on an arm process",
       rig::control::run_learn_world_command},
      {"mcu-config", "write the control-host firmware's configuration sector (map, start, node)",
       rig::control::run_mcu_config_command},
  };
  return rig::cli::dispatch(app, subcommands, argc, argv, 1);
}
