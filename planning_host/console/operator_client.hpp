// `planning_host operator` (and tools/operator, which runs it): the live operator console
// from a terminal — the same endpoint and commands as the page (console_server.hpp).
#pragma once

#include <string>
#include <vector>

namespace rig::planning {

// Exit status: 0 accepted (or status/watch ran), 1 bad command or usage, 2 refused by the
// planner, 3 the console cannot be reached or did not answer, 4 console token missing or wrong.
int run_operator_command(const std::vector<std::string>& args);

}  // namespace rig::planning
