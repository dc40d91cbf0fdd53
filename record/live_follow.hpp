// live_follow: a run served live while it runs (issue 31 point 2, first part): follows the
// run folder's growing candump.log and the robot's live pose file (robot --pose-file, the
// operator console's truth) and publishes on a FoxgloveServer:
//   /map          foxglove.SceneUpdate   once a second (a viewer that joins late sees it)
//   /can/frames   rig.CanFrame           every new line of candump.log, at its bus time
//   /truth/pose   foxglove.PoseInFrame   each new pose of the pose file, at the wall clock
// The same schemas and payloads as run.mcap (foxglove/planner_streams.hpp). Polls every 50 ms
// until stop_flag is set; a file that does not exist yet is waited for.
#pragma once

#include <csignal>
#include <optional>
#include <string>
#include <vector>

#include "foxglove/foxglove_server.hpp"
#include "route/route_map.hpp"

namespace rig::record {

struct FollowInputs {
  route::RouteMap map;
  std::vector<route::Cell> true_blocks;
  std::string candump_path;
  std::string pose_path;  // "" = none
};

// Serves on `access` until stop_flag is set: nullopt then, or why it could not listen.
// Throws std::runtime_error on a malformed candump line.
std::optional<std::string> serve_run_live(const FollowInputs& in, const foxglove::ServerAccess& access,
                                          const volatile std::sig_atomic_t& stop_flag);

}  // namespace rig::record
