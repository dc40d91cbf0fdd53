// `planning_host fleet-serve`: one planning host for several robots, each behind its own
// control host (node 1..N) on one CAN interface (FleetServer over link/fleet_link.hpp).
#pragma once

#include <string>
#include <vector>

namespace rig::planning::fleet {

// Exit status: 0 every robot at its goal, 2 the fleet cannot be planned, 1 bad input,
// 3 timeout, 4 CAN failure.
int run_fleet_serve_command(const std::vector<std::string>& args);

}  // namespace rig::planning::fleet
