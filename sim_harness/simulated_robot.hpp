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

namespace CLI {
class App;
}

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

// Adds the robot's options (--map and --start required) to a subcommand's parser
// (util/cli.hpp), each with its unit and default in --help; parsing writes them into `o`.
void add_robot_options(CLI::App& app, RobotOptions& o);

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
