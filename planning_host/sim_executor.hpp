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

class SimExecutor {
 public:
  SimExecutor(route::RouteMap lines, const std::vector<route::Cell>& obstacles, route::State robot,
              double odometry_noise_m = 0.0, std::uint64_t seed = 1);
  // Runs one action from the robot's true state (the command's `state` is the planner's
  // belief and is not trusted). A go-ahead stops after `max_cells` cells short of its
  // decision point and reports Interrupted: what the executor knew when its host was
  // killed mid-action (tests).
  route::ExecReport execute(const Command& cmd, int max_cells = std::numeric_limits<int>::max());
  route::State robot() const { return robot_; }
  int cells_travelled() const { return cells_travelled_; }  // [cells], all actions so far
  bool obstacle(route::Cell c) const;

 private:
  route::RouteMap lines_;
  std::vector<unsigned char> obstacle_;
  route::State robot_;
  route::Cell last_dp_;
  int along_ = 0;           // signed displacement from last_dp_ along robot_.dir [cells]
  int cells_travelled_ = 0;
  double noise_m_;
  route::SplitMix64 rng_;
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
