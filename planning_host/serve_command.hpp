// `planning_host serve`: the planner behind the CAN data channel, serving one control host
// (link/session.hpp, planning_host/link_server.hpp), until the goal is reached.
#pragma once

#include <string>
#include <vector>

namespace rig::planning {

// Exit status: 0 goal reached, 2 goal unreachable, 1 bad input, 3 no progress before
// --timeout, 4 the CAN interface failed.
int run_serve_command(const std::vector<std::string>& args);

}  // namespace rig::planning
