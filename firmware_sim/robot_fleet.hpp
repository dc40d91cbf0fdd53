// The `robot` process serving several bodies in one world (`robot --robot NAME:X,Y,D ...`):
// one hardware port "@rig-port-NAME" per robot, each served on a thread of its own by a
// PortServer over FleetLockstep (fleet.hpp), one world control socket for the whole
// fleet, and at exit one truth log per robot (fleet_truth_log_path).
#pragma once

#include <csignal>
#include <string>
#include <vector>

#include "firmware_sim/fleet.hpp"

namespace rig::sim {

struct FleetRunOptions {
  std::vector<FleetRobot> robots;
  std::string world_name = "rig-world";
  std::string truth_log;  // "" = none
  std::uint64_t seed = 1;
};

// Runs until `stop` is set (a signal handler's flag). Returns the process exit code;
// errors (a port name taken, a truth log that cannot be written) go to stderr, named.
int run_fleet(World world, const FleetRunOptions& options, const volatile std::sig_atomic_t& stop);

}  // namespace rig::sim
