// control_host: the control host's command. Subcommands: run (offline: a list of actions on
// the simulated robot). The integration adds a link mode beside it.
#include <cstdio>
#include <iostream>
#include <string>
#include <variant>
#include <vector>

#include "control_host/run_command.hpp"
#include "control_host/serve_command.hpp"

namespace {

const char* const kUsage =
    "usage: control_host COMMAND [options]\n"
    "  run    execute a list of actions on the simulated robot (control_host run --help)\n"
    "  serve  execute the planner's actions over the CAN link on a robot process\n"
    "         (control_host serve --help)\n"
    "  --help this text\n";

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fputs("control_host: no command given (see --help)\n", stderr);
    return 1;
  }
  const std::string cmd = argv[1];
  if (cmd == "-h" || cmd == "--help") {
    std::fputs(kUsage, stdout);
    return 0;
  }
  if (cmd == "run") {
    const std::vector<std::string> args(argv + 2, argv + argc);
    for (const auto& a : args)
      if (a == "-h" || a == "--help") {
        std::fputs(rig::control::run_usage().c_str(), stdout);
        return 0;
      }
    auto parsed = rig::control::parse_run_args(args);
    if (auto* e = std::get_if<std::string>(&parsed)) {
      std::fprintf(stderr, "control_host run: %s\n", e->c_str());
      return 1;
    }
    return rig::control::run_offline(std::get<rig::control::RunOptions>(parsed), std::cout, std::cerr);
  }
  if (cmd == "serve") return rig::control::run_serve_command(std::vector<std::string>(argv + 2, argv + argc));
  std::fprintf(stderr, "control_host: unknown command '%s' (see --help)\n", cmd.c_str());
  return 1;
}
