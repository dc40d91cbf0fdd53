// `control_host learn-world`: the control host as the executing end of learning by
// experiment (issue 11): the planner's LearnAssign primitives over the CAN link are
// performed by the arm process (firmware_sim's `arm`, through RemoteManipulator), exactly
// once (ExperimentServer), until stopped with SIGTERM/SIGINT.
#pragma once

#include <string>
#include <vector>

namespace rig::control {

// Exit status: 0 stopped by a signal, 1 bad input, 4 CAN failure, 5 the arm went away.
int run_learn_world_command(const std::vector<std::string>& args);

}  // namespace rig::control
