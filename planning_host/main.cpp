// planning_host: the planning host's command line. One binary, one subcommand per job.
#include <cstring>
#include <iostream>
#include <string>
#include <string_view>
#include <vector>

#include "planning_host/plan_command.hpp"
#include "planning_host/serve_command.hpp"
#include "planning_host/learn/learn_cli.hpp"

namespace {

struct Subcommand {
  std::string_view name;
  std::string_view summary;
  int (*run)(const std::vector<std::string>& args);
};

// Add subcommands here.
constexpr Subcommand kSubcommands[] = {
    {"plan", "plan and execute a route on a simulated robot (§2, §3.1)", rig::planning::run_plan_command},
    {"serve", "plan for a control host over the CAN data channel", rig::planning::run_serve_command},
    {"learn", "learn a rule's precondition by experiment (§3.2)", rig::learn::run_learn_command},
};

void usage(std::ostream& out) {
  out << "usage: planning_host <subcommand> [options]   (planning_host <subcommand> --help)\n\n"
         "The planning host of the interactive-planning rig (Nagata & Tsukamoto, ETL).\n\n"
         "subcommands:\n";
  for (const auto& s : kSubcommands) out << "  " << s.name << std::string(10 - s.name.size(), ' ') << s.summary << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    usage(std::cerr);
    return 1;
  }
  const std::string_view cmd = argv[1];
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    usage(std::cout);
    return 0;
  }
  for (const auto& s : kSubcommands)
    if (s.name == cmd) return s.run(std::vector<std::string>(argv + 2, argv + argc));
  std::cerr << "planning_host: unknown subcommand '" << cmd << "' (see planning_host --help)\n";
  return 1;
}
