// `control_host serve`: the executive against a robot process (firmware_sim's `robot`,
// through RemoteHardwarePort), taking its actions from the planner over the CAN data
// channel (LinkActionSource), until stopped with SIGTERM/SIGINT.
#pragma once

#include <string>
#include <vector>

namespace rig::control {

// Exit status: 0 stopped by a signal, 1 bad input, 4 CAN failure, 5 the robot went away.
int run_serve_command(const std::vector<std::string>& args);

}  // namespace rig::control
