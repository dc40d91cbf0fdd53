// route: the route domain both hosts share — headings, grid cells, robot states
// S(x, y, dir), actions, execution reports, and the ASCII route map.
//
// Conventions (PAPER.md §3.1): x is the column, y the row, both from 0, (0,0) top left,
// y grows towards S. Facing S, turn-left faces E.
//
// Everything here is plain value types and pure functions: no allocation except inside
// RouteMap (which owns its grid) and the text helpers that return std::string.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace rig::route {

enum class Dir : std::uint8_t { N = 0, E = 1, S = 2, W = 3 };

constexpr Dir turn_left(Dir d) { return static_cast<Dir>((static_cast<int>(d) + 3) % 4); }
constexpr Dir turn_right(Dir d) { return static_cast<Dir>((static_cast<int>(d) + 1) % 4); }
constexpr Dir turn_around(Dir d) { return static_cast<Dir>((static_cast<int>(d) + 2) % 4); }
constexpr int dx(Dir d) { return d == Dir::E ? 1 : d == Dir::W ? -1 : 0; }
constexpr int dy(Dir d) { return d == Dir::S ? 1 : d == Dir::N ? -1 : 0; }

char dir_letter(Dir d);                          // 'N', 'E', 'S', 'W'
// The heading of a grid direction as an angle in the world frame both the simulator and
// the executive's odometry use (X east, Y north, counter-clockwise): E 0, N pi/2, W pi,
// S -pi/2. [rad]
double heading_rad(Dir d);
std::optional<Dir> dir_from_letter(char c);      // accepts upper or lower case

struct Cell {
  int x = 0;
  int y = 0;
  friend constexpr bool operator==(Cell, Cell) = default;
};
constexpr Cell step(Cell c, Dir d) { return {c.x + dx(d), c.y + dy(d)}; }
constexpr int manhattan(Cell a, Cell b) {
  return (a.x > b.x ? a.x - b.x : b.x - a.x) + (a.y > b.y ? a.y - b.y : b.y - a.y);
}

// S(x, y, dir): where the (real or virtual) robot stands and which way it faces.
struct State {
  int x = 0;
  int y = 0;
  Dir dir = Dir::N;
  constexpr Cell cell() const { return {x, y}; }
  friend constexpr bool operator==(const State&, const State&) = default;
};

std::string to_string(State s);                          // "S(3,3,S)"
// Parses "X,Y,D" (as on the command lines), e.g. "3,3,S". Returns nullopt on any error.
std::optional<State> parse_state(std::string_view text);
// Parses "X,Y" (a cell on the command lines), e.g. "7,9". nullopt on any error.
std::optional<Cell> parse_cell(std::string_view text);

// The action commands the execution unit understands (PAPER.md §3.1).
enum class Action : std::uint8_t {
  GoAhead = 0,    // follow the route line to the next decision point and stop there
  TurnLeft = 1,   // rotate in place until the line on the left is acquired
  TurnRight = 2,
  TurnAround = 3,
  Stop = 4,
};
constexpr int kActionCount = 5;
std::string_view action_name(Action a);                      // "go-ahead", "turn-left", ...
std::optional<Action> parse_action(std::string_view name);   // inverse of action_name

// Why an execution failed. Values are part of the link protocol: append only (the
// ExecReport field has 3 bits, so 7 is the last value it can carry).
enum class FailReason : std::uint8_t {
  None = 0,
  LineEnded = 1,   // the line stopped where the map promised more route
  Obstacle = 2,    // something stands on the route ahead
  Timeout = 3,     // the action took longer than its budget
  LineLost = 4,    // the line vanished from view while following or turning
  Cancelled = 5,   // the planner retracted the action before it ran
  Interrupted = 6, // the control host restarted while the action ran (it stopped midway)
  TargetNotAhead = 7,  // a go-ahead whose decision point is not ahead of the robot on its
                       // heading (its pose and the plan disagree); nothing was driven
};
constexpr FailReason kLastFailReason = FailReason::TargetNotAhead;
std::string_view fail_reason_name(FailReason r);            // "line-ended", ...
std::optional<FailReason> parse_fail_reason(std::string_view name);

// What the executor knows after an action: enough for the planner to estimate S(?, y, dir).
// Where the robot stands = last_decision_point + distance_since_dp_m along `heading`.
struct ExecReport {
  bool ok = true;
  FailReason reason = FailReason::None;
  Cell last_decision_point;            // the last decision point the robot passed or stood on
  Dir heading = Dir::N;                // heading at the end of the action
  // SIGNED displacement along `heading` from last_decision_point (odometry) [m]: not the
  // path length. Negative when the robot stands behind the decision point, as after
  // passing it, turning round mid-edge and driving back part of the way.
  double distance_since_dp_m = 0.0;
  // false: the executor cannot vouch for the position (it is off the line through the
  // decision point, its estimate and the plan disagree, or the number did not fit the
  // wire). Such a report must not be used to record a finding about the route.
  bool position_trusted = true;
};

// World geometry shared by the simulator and the planner's estimator: the distance
// between the centres of two neighbouring grid cells.
constexpr double kCellPitch_m = 0.5;  // [m]

}  // namespace rig::route
