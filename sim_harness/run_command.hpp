// `control_host run`: executes a list of actions on the simulated robot (offline: no
// planner, no link) and prints each action's outcome and the final pose estimate.
// Exit status: 0 all actions succeeded, 3 one failed (its report is printed), 1 bad input.
#pragma once

#include <iosfwd>
#include <string>
#include <variant>
#include <vector>

#include "sim_harness/simulated_robot.hpp"
#include "route/route.hpp"

namespace rig::control {

struct RunOptions {
  RobotOptions robot;
  std::vector<route::Action> actions;   // --actions A[,A...]
  double max_seconds = 600.0;           // --max-seconds: simulated time limit
};

// Parses the arguments after "run". Returns the options or a one-line error naming the
// option (`--help` is not parsed here: run_command prints it).
std::variant<RunOptions, std::string> parse_run_args(const std::vector<std::string>& args);

// `control_host run ARGS`: prints --help or a bad argument's reason (status 1), else runs.
int run_command(const std::vector<std::string>& args);

// Runs it; writes the outcome to out and errors to err; returns the exit status.
int run_offline(const RunOptions& options, std::ostream& out, std::ostream& err);

}  // namespace rig::control
