// `control_host mcu-config`: writes the control-host firmware's configuration sector
// (control_host/firmware/control_config.hpp) — node id, tick rate, start state and the
// planner's route map — as a file for the flashing tool (QEMU: -device loader).
#pragma once

#include <string>
#include <vector>

namespace rig::control {

// Exit status: 0 written, 1 bad input (its reason on stderr; nothing written).
int run_mcu_config_command(const std::vector<std::string>& args);

}  // namespace rig::control
