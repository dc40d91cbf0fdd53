// SimExecutor: the offline execution unit for `planning_host plan` and the tests. Its
// world is the map's route lines with obstacles standing on some cells (--block) that
// the planner does not know until the robot runs into them.
//
// go-ahead follows the line to the next decision point of the lines; an obstacle on the
// next cell stops the robot in front of it (fail: obstacle); a missing line fails with
// line-ended. A turn fails (line-lost) when there is no line in the new heading. The
// report carries what a real executor knows: the last decision point passed, the
// heading and the signed displacement along it from that point (negative after a
// turn-around mid-edge), with optional seeded noise.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "planning_host/planner.hpp"
#include "route/map_generator.hpp"

namespace rig::planning {

// What the execution side does instead of an action as planned (tests: fault mixes). A
// go-ahead's fault leaves any other action alone.
struct SimFault {
  enum class Kind : std::uint8_t {
    None,
    RefuseGoAhead,  // a go-ahead refused as target-not-ahead, as the executive does when its
                    // pose and the plan disagree: nothing driven, the position untrusted
    Interrupt,      // a go-ahead cut short after `cells` cells (the executor's restart)
    Untrusted,      // the action runs; its report does not vouch for the position
  };
  Kind kind = Kind::None;
  int cells = 0;  // Interrupt [cells]
};

class SimExecutor {
 public:
  // Asked before every action with the command and the robot's true state.
  using FaultFn = std::function<SimFault(const Command&, route::State robot)>;

  SimExecutor(route::RouteMap lines, const std::vector<route::Cell>& obstacles, route::State robot,
              double odometry_noise_m = 0.0, std::uint64_t seed = 1);
  // Runs one action from the robot's true state (the command's `state` is the planner's
  // belief and is not trusted). A go-ahead stops after `max_cells` cells short of its
  // decision point and reports Interrupted: what the executor knew when its host was
  // killed mid-action (tests).
  route::ExecReport execute(const Command& cmd, int max_cells = std::numeric_limits<int>::max());
  void set_faults(FaultFn f) { faults_ = std::move(f); }
  route::State robot() const { return robot_; }
  int cells_travelled() const { return cells_travelled_; }  // [cells], all actions so far
  bool obstacle(route::Cell c) const;

 private:
  route::ExecReport run(const Command& cmd, int max_cells);  // the action as the world allows it
  route::ExecReport report(bool ok, route::FailReason why);  // what the executor knows now
  route::RouteMap lines_;
  std::vector<unsigned char> obstacle_;
  route::State robot_;
  route::Cell last_dp_;
  int along_ = 0;           // signed displacement from last_dp_ along robot_.dir [cells]
  int cells_travelled_ = 0;
  double noise_m_;
  route::SplitMix64 rng_;
  FaultFn faults_;
};

// Drives the planner with the simulated executor until the goal is reached or found
// unreachable: the executor keeps up to `window` actions queued (its side of DEQ_E),
// answers every cancellation request by dropping the queued action, and reports each
// executed action in order. `after_round(executed)` runs at the start of every round
// (before the executor's requests) and once at the end, with the number of actions
// executed so far
// (the command line prints the trace and injects operator input there). Bounded by
// `max_rounds`.
struct SimRun {
  PlannerStatus status = PlannerStatus::Planning;
  std::vector<Command> executed;   // in execution order, failed ones included
  std::string error;               // non-empty when the run stopped for an internal reason
};
SimRun drive(Planner& planner, SimExecutor& world, std::size_t window,
             const std::function<void(std::size_t executed)>& after_round = {}, std::size_t max_rounds = 1'000'000);

}  // namespace rig::planning
