// World: the real floor the robot drives on — the map's route cells painted as lines,
// plus the truth the planner does not know: obstacles, vanished pieces of line, routes the
// map lacks. Built from the same ASCII map (route/route_map.hpp) plus a truth overlay.
//
// Truth overlay / control commands (one grammar, used by overlay files, the control
// socket and tools): one command per line, '#' or ';' starts a comment, X Y are map cell
// coordinates (x column, y row from the top left, as in the map file).
//   block X Y          an obstacle (look.block_side_m square) stands on cell (X, Y)
//   unblock X Y        removes every obstacle centred inside cell (X, Y)
//   vanish X Y         the line of route cell (X, Y) has gone (the floor shows there)
//   restore X Y        cell (X, Y) is painted as the map says again
//   route X Y          cell (X, Y) is a route the map lacks
//   obstacle X Y SIDE  an obstacle centred at fractional cell coordinates (X, Y), SIDE [m]
//   clear              back to the plain map: no obstacles, no edits
//   status             (no change) lists the edits
// Painting: each true route cell is joined to its true route neighbours by a stripe of
// line_width_m between cell centres, with a round cap at the centre; obstacles are dark
// squares over everything.
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hal/camera_geometry.hpp"
#include "camera_emu/floor.hpp"
#include "route/route_map.hpp"

namespace rig::sim {

struct WorldLook {
  double line_width_m = 0.05;     // [m] painted route line
  std::uint8_t floor_grey = 70;   // line contrast = line_grey - floor_grey
  std::uint8_t line_grey = 200;
  std::uint8_t obstacle_grey = 15;
  double block_side_m = 0.30;     // [m] obstacle placed by `block`
  double margin_m = 1.0;          // [m] floor beyond the outermost cell centres
  double px_per_m = 200.0;        // floor image resolution (lowered for maps so large
                                  // that the floor would exceed kMaxFloorPixels)
};
constexpr double kMaxFloorPixels = 64e6;  // one byte each

struct Obstacle {
  double x_cells = 0.0;  // fractional cell coordinates of the centre
  double y_cells = 0.0;
  double side_m = 0.3;   // [m]
};

// The outcome of one command: ok, and a message (the error, or `status` output).
struct CommandResult {
  bool ok = true;
  std::string message;
};

class World {
 public:
  explicit World(route::RouteMap map, WorldLook look = {});

  CommandResult apply(std::string_view command);
  // Applies every line of an overlay; stops at the first bad line, reported as
  // "name:line: message".
  CommandResult apply_overlay(std::string_view text, std::string_view name);
  CommandResult load_overlay(const std::string& path);

  const route::RouteMap& model_map() const { return model_; }
  const route::RouteMap& true_routes() const { return truth_; }
  const std::vector<Obstacle>& obstacles() const { return obstacles_; }
  const WorldLook& look() const { return look_; }
  bool has_obstacle_in(route::Cell c) const;
  std::string status() const;
  std::uint64_t revision() const { return revision_; }  // bumps on every change

  // The painted floor, repainted on first use after a change (allocation-free repaint).
  const camera::Floor& floor();

  // Other robots' bodies (firmware_sim/fleet.hpp), painted as dark squares over
  // everything like obstacles, but a layer of their own: moving them repaints only the
  // squares they leave and enter (the floor under them is kept aside), not the map. Not
  // commands and not in status(): bodies are where the robots are, not world edits.
  void set_bodies(std::span<const Obstacle> bodies);
  const std::vector<Obstacle>& bodies() const { return bodies_; }

 private:
  void repaint();
  void paint_bodies();
  route::RouteMap model_;
  route::RouteMap truth_;
  std::vector<Obstacle> obstacles_;
  WorldLook look_;
  camera::Floor floor_;
  std::uint64_t revision_ = 1;
  std::uint64_t painted_revision_ = 0;
  std::vector<Obstacle> bodies_;
  std::unique_ptr<camera::Floor> unbodied_;  // the floor without bodies, once there are any
};

// World coordinates of a cell centre and of a state (camera_geometry.hpp frame).
camera::Pose2 world_pose(route::State s);
double world_x(double x_cells);
double world_y(double y_cells);

}  // namespace rig::sim
