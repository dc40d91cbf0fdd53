// planning_host: the planning host's command line. One binary, one subcommand per job.
#include "planning_host/console/operator_client.hpp"
#include "planning_host/fleet/fleet_command.hpp"
#include "planning_host/fleet/fleet_serve_command.hpp"
#include "planning_host/learn/learn_cli.hpp"
#include "planning_host/plan_command.hpp"
#include "planning_host/serve_command.hpp"
#include "util/cli.hpp"

int main(int argc, char** argv) {
  CLI::App app{"", "planning_host"};
  rig::cli::configure(app,
                      "usage: planning_host <subcommand> [options]   (planning_host <subcommand> --help)\n\n"
                      "The planning host of the interactive-planning rig (Nagata & Tsukamoto, ETL).\n",
                      "");
  // Add subcommands here.
  const std::vector<rig::cli::Subcommand> subcommands = {
      {"plan", "plan and execute a route on a simulated robot (§2, §3.1)", rig::planning::run_plan_command},
      {"serve", "plan for a control host over the CAN data channel", rig::planning::run_serve_command},
      {"operator", "talk to a running serve's or fleet-serve's operator console", rig::planning::run_operator_command},
      {"learn", "learn a rule's precondition by experiment (§3.2)", rig::learn::run_learn_command},
      {"fleet", "plan several robots on one map without conflicts", rig::planning::fleet::run_fleet_command},
      {"fleet-serve", "plan for several control hosts on one CAN bus (one robot each)",
       rig::planning::fleet::run_fleet_serve_command},
  };
  return rig::cli::dispatch(app, subcommands, argc, argv, 1);
}
