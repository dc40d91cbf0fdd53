// The `robot` process serving several bodies in one world (`robot --robot NAME:X,Y,D ...`):
// one hardware port "@rig-port-NAME" per robot, each served on a thread of its own by a
// PortServer over FleetLockstep (fleet.hpp), one world control socket for the whole
// fleet, and at exit one truth log per robot (fleet_truth_log_path).
#pragma once

#include <csignal>
#include <optional>
#include <string>
#include <vector>

#include "firmware_sim/fleet.hpp"
#include "firmware_sim/port_server.hpp"

namespace rig::sim {

// One robot's own event (sim_events.hpp), keyed to that robot's clock, body and actions.
struct FleetEvent {
  std::size_t robot = 0;  // index into FleetRunOptions::robots
  SimEvent event;
};

struct FleetRunOptions {
  std::vector<FleetRobot> robots;
  std::vector<FleetEvent> events;
  // Appended: "hold NAME t=T robot=R" as a hold freezes the clock, and at exit every
  // robot's fired events ("fired R: ...") and "unfired events remain (R)". "" = none.
  std::string event_log;
  std::string world_name = "rig-world";
  std::string truth_log;  // "" = none
  std::uint64_t seed = 1;
  // The truth offered live for the operator console (truth_file.hpp), one file a robot:
  // POSE_FILE.NAME, rewritten every 100 ms of wall time and at every hold. "" = none.
  std::string pose_file;
};

// One PortServer per robot on `clock`'s ports ("@rig-port-NAME"): each attaches its robot
// to the clock while a control host is connected, and tells that host the clock is shared
// (kReplySharedClock: an idle control host ticks on rather than hold every robot).
// nullopt with *error naming the robot when its port name is taken.
std::optional<std::vector<PortServer>> open_fleet_ports(FleetSim& fleet, FleetLockstep& clock, std::string* error);

// Runs until `stop` is set (a signal handler's flag). Returns the process exit code;
// errors (a port name taken, a truth log that cannot be written) go to stderr, named.
int run_fleet(World world, const FleetRunOptions& options, const volatile std::sig_atomic_t& stop);

}  // namespace rig::sim
