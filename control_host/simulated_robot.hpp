// SimulatedRobot: the robot the control host drives when there is no real one — map, real
// world (truth overlay, --block, --vanish), Sim and its hardware port — built from
// command-line options. Shared by `control_host run` and the link mode the integration
// adds, so both read the same options the same way.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "firmware_sim/sim.hpp"
#include "route/route_map.hpp"

namespace rig::control {

struct RobotOptions {
  std::string map_path;                 // --map FILE
  route::State start;                   // --start X,Y,D
  bool have_start = false;
  std::vector<route::Cell> blocks;      // --block X,Y: obstacles on route cells
  std::vector<route::Cell> vanished;    // --vanish X,Y: pieces of line that have gone
  std::string overlay_path;             // --overlay FILE: truth overlay (firmware_sim/world.hpp)
  std::uint64_t seed = 1;               // --seed N
  std::string frames_dir;               // --frames DIR: PNG per frame
  std::string trace_path;               // --trace FILE: the simulator's truth log
  std::string world_socket;             // --world-socket NAME: live edits (tool `world`)
  double time_scale = 0.0;              // --realtime SCALE; 0 = lockstep
  bool noise = true;                    // --no-noise: no odometry or camera noise
  int camera_width = 64;                // --camera WxH
  int camera_height = 48;
  double line_width_m = 0.05;           // --line-width M: painted line width [m]
  int contrast_grey = 130;              // --contrast G: line minus floor grey (floor 70)
  double exposure_s = 0.0;              // --blur S: motion blur over an S-second exposure
};

// The options' help lines, for the subcommands' usage texts.
extern const char* const kRobotOptionsUsage;

enum class OptionParse { NotMine, Consumed, Error };
// Consumes args[i] (and its value, advancing i) when it is a robot option.
OptionParse parse_robot_option(const std::vector<std::string>& args, std::size_t& i, RobotOptions& o,
                               std::string* error);

struct SimulatedRobot {
  route::RouteMap map;                                  // the model map (what the planner knows)
  std::unique_ptr<sim::Sim> sim;                        // the real world and body
  std::unique_ptr<sim::WorldControlServer> control;     // when --world-socket
  std::unique_ptr<sim::SimHardwarePort> port;           // the control host's only way in
};

// Loads the map, applies the truth, places the robot at the start. nullptr + *error (one
// line naming the option or file) on bad input.
std::unique_ptr<SimulatedRobot> make_simulated_robot(const RobotOptions& o, std::string* error);

}  // namespace rig::control
