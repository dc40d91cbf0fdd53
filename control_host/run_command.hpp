// `control_host run`: executes a list of actions on the simulated robot (offline: no
// planner, no link) and prints each action's outcome and the final pose estimate.
// Exit status: 0 all actions succeeded, 3 one failed (its report is printed), 1 bad input.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <variant>
#include <vector>

#include "route/route.hpp"

namespace rig::control {

struct RunOptions {
  std::string map_path;
  route::State start;
  std::vector<route::Action> actions;
  std::vector<route::Cell> blocks;      // --block X,Y: obstacles on route cells
  std::vector<route::Cell> vanished;    // --vanish X,Y: pieces of line that have gone
  std::string overlay_path;             // --overlay FILE: truth overlay (firmware_sim/world.hpp)
  std::uint64_t seed = 1;
  std::string frames_dir;               // --frames DIR: PNG per frame
  std::string trace_path;               // --trace FILE: the simulator's truth log
  std::string world_socket;             // --world-socket NAME: live edits (tool `world`)
  double time_scale = 0.0;              // --realtime SCALE; 0 = lockstep
  bool noise = true;                    // --no-noise: no odometry or camera noise
  int camera_width = 64;                // --camera WxH
  int camera_height = 48;
  double max_seconds = 600.0;           // --max-seconds: simulated time limit
};

extern const char* const kRunUsage;

// Parses the arguments after "run". Returns the options or a one-line error.
std::variant<RunOptions, std::string> parse_run_args(const std::vector<std::string>& args);

// Runs it; writes the outcome to out and errors to err; returns the exit status.
int run_offline(const RunOptions& options, std::ostream& out, std::ostream& err);

}  // namespace rig::control
