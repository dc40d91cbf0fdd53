// fleet_plan: a plan for several robots on one route map (issue 13), checked and made
// safe to execute when timing drifts.
//
// Time is counted in ticks: one tick is the time to drive one cell (route::kCellPitch_m).
// A robot's plan is a contiguous sequence of steps, each a motion between decision points
// (the robot stops, turns and waits only there, PAPER.md §3.1). While a step runs, the robot
// HOLDS every cell the step can touch, for the whole closed interval [start, end] of ticks:
//   go-ahead     from.cell() and every cell of the leg up to to.cell();  cells ticks
//   turn-left, turn-right                from.cell();                      kTurnTicks
//   turn-around                          from.cell();                      kTurnAroundTicks
//   wait                                 from.cell();                      kWaitTicks
// Before its first step a robot holds its start; after its last step it is PARKED: it holds
// its goal cell for ever. Two robots conflict when they hold one cell at one tick. Holding
// the whole leg is deliberately coarse: the line follower cannot stop between decision
// points, so a leg must be clear before a robot enters it, and with whole-leg holds the
// execution dependencies below never form a cycle.
//
// Memory: a step is 32 bytes; a plan owns its steps. Everything is single-threaded.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "planning_host/route_model.hpp"
#include "route/route.hpp"

namespace rig::planning::fleet {

using Tick = std::int32_t;  // [tick] one tick: driving one cell
constexpr Tick kForever = std::numeric_limits<Tick>::max();
constexpr Tick kTurnTicks = 1;        // [tick] turn-left, turn-right
constexpr Tick kTurnAroundTicks = 2;  // [tick]
constexpr Tick kWaitTicks = 1;        // [tick]

enum class Motion : std::uint8_t { GoAhead, TurnLeft, TurnRight, TurnAround, Wait };
const char* motion_name(Motion m);  // "go-ahead", "turn-left", ..., "wait"

struct Step {
  Motion motion = Motion::Wait;
  route::State from;
  route::State to;
  Tick start = 0;  // [tick] the robot holds the step's cells over [start, end]
  Tick end = 0;    // [tick]
  int cells = 0;   // go-ahead: cells travelled (>= 1); otherwise 0
};

// Calls f(cell) for every cell the step holds (see the file comment).
template <class F>
void for_each_held_cell(const Step& s, F&& f) {
  route::Cell c = s.from.cell();
  f(c);
  for (int i = 0; i < s.cells; ++i) {
    c = route::step(c, s.from.dir);
    f(c);
  }
}

struct RobotPlan {
  route::State start;
  std::vector<Step> steps;  // contiguous: steps[k].start == steps[k-1].end, steps[0].start == 0
  Tick arrival() const { return steps.empty() ? 0 : steps.back().end; }  // [tick] parked from then on
  route::State final_state() const { return steps.empty() ? start : steps.back().to; }
};

struct FleetPlan {
  std::vector<RobotPlan> robots;  // index = robot
  Tick sum_of_costs() const;      // [tick] sum of arrivals
  Tick makespan() const;          // [tick] the latest arrival
};

// Two robots holding one cell at one tick.
struct Conflict {
  int robot_a = 0;  // robot_a < robot_b
  int robot_b = 0;
  route::Cell cell;
  Tick tick = 0;  // the earliest tick at which both hold the cell
};

// The conflict with the earliest tick (then lowest cell, then robots), or nullopt. It only
// replays the steps' holds, parking included, and so checks the planners independently.
// Cost: O(holds^2) per cell in the worst case.
std::optional<Conflict> first_conflict(const FleetPlan& plan);

// Why the plan is not a plan of legal motions on the model, or nullopt: steps not
// contiguous, a leg that is not the model's (not open, wrong end, wrong length), a turn
// towards no passable route, a duration that is not the motion's.
std::optional<std::string> illegal_motion(const RouteModel& model, const FleetPlan& plan);

// Execution dependencies (an action dependency graph, Hönig et al. 2019): step (robot,
// step) may start only after each listed step of another robot has ENDED. Listed: for each
// other robot and each cell the step holds, the latest step of that robot that holds the
// cell and ends before this step starts in the plan (one entry per other robot: its steps
// end in order). Every dependency points to an earlier end in plan time, so the graph has
// no cycle and execution cannot deadlock; whatever the actual durations, two robots
// never hold one cell at once (tested by simulation in fleet_test). Cost: O(steps * cells
// held * steps holding each cell).
struct StepRef {
  int robot = 0;
  int step = 0;
  friend bool operator==(const StepRef&, const StepRef&) = default;
};
using Dependencies = std::vector<std::vector<std::vector<StepRef>>>;  // [robot][step] -> steps
Dependencies execution_dependencies(const FleetPlan& plan);

}  // namespace rig::planning::fleet
