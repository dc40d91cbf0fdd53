// `planning_host fleet`: plans several robots on one route map and prints each robot's
// steps with their ticks and execution dependencies (fleet_planner.hpp).
#pragma once

#include <string>
#include <vector>

#include "planning_host/fleet/fleet_planner.hpp"
#include "util/cli.hpp"

namespace rig::planning::fleet {

// Exit status: 0 a plan was found, 1 no plan (the reason is printed), 2 bad input.
int run_fleet_command(const std::vector<std::string>& args);

// A robot on a command line: NAME:X,Y,D:X,Y[,D] (name, start state, goal cell and heading).
cli::ValueForm<RobotTask> robot_form();

}  // namespace rig::planning::fleet
