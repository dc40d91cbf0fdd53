// lns_repair: anytime repair of a conflict-free fleet plan by large neighbourhood search
// (MAPF-LNS, Li et al., IJCAI 2021): each round takes a few robots out of the plan,
// re-plans them one after another in space and time around all the others
// (SpaceTimeSearch, prioritised within the neighbourhood, in a random order) and keeps
// the result when the sum of arrival ticks went down. The plan stays conflict-free
// after every round, so it can be stopped at any time (anytime).
//
// Neighbourhoods alternate between (a) a robot drawn in proportion to its delay over its
// lone cost, with the robots whose holds touch its lone route (those in its way), and (b)
// robots drawn at random. Cost per round: O(neighbourhood * one space-time search) plus
// O(cells held by the whole plan) to build the reservation table.
#pragma once

#include <vector>

#include "planning_host/fleet/fleet_planner.hpp"

namespace rig::planning::fleet {

struct RepairOutcome {
  int rounds = 0;    // rounds run
  int accepted = 0;  // rounds that lowered the sum of arrivals
};

// Improves `plan` (conflict-free, a plan of `tasks`) in place within options.repair_rounds
// and options.repair_time_ms (when > 0), drawing from options.seed. Never makes it worse.
RepairOutcome repair_by_lns(SpaceTimeSearch& search, const std::vector<RobotTask>& tasks, FleetPlan& plan,
                            const FleetOptions& options);

}  // namespace rig::planning::fleet
