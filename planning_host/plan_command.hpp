// `planning_host plan`: the planner against the offline simulated executor.
#pragma once

#include <string>
#include <vector>

namespace rig::planning {

// Runs the subcommand with its own arguments (without "plan"). Returns the exit status:
// 0 goal reached, 2 goal unreachable, 1 bad input. Output to stdout, errors to stderr.
int run_plan_command(const std::vector<std::string>& args);

}  // namespace rig::planning
