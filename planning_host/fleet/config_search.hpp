// config_search: a complete fleet planner — a search over configurations of every robot
// at once, LaCAM (Okumura, AAAI 2023), with a PIBT-style successor (Okumura et al., AIJ
// 2022), adapted to this model's motions of different durations and whole-leg holds
// (fleet_plan.hpp). Why this method: README.md, "The complete planner".
//
// A configuration is, per robot, the step it is in (from node, motion) and the ticks left
// of it; before its first step a robot is in a virtual step that holds its start. The
// configurations reachable do not depend on the tick, so the set is finite. At a
// configuration the robots whose step ends (the deciders) choose their next motions at
// once; a motion is allowed when none of its cells is held at that tick by another robot's
// current or newly chosen step. Since every step holds its cells over its whole closed
// interval, checking each new step against the steps held at its first tick is enough for
// the plan to be conflict-free (first_conflict agrees; tested). The search then jumps to
// the next tick at which some step ends.
//
// LaCAM's two levels: the high level is a depth-first search over configurations; each
// configuration keeps a breadth-first tree of constraints "decider i takes motion m" that
// it grows lazily, one constraint node per visit, and a successor is generated under
// each. Every combination of the deciders' motions is tried before a configuration is
// dropped, so the search finds a plan whenever one exists and reports "no plan" only when
// every reachable configuration was searched (complete, not optimal).
//
// The successor (PIBT): deciders in priority order (robots not at their goal gain
// priority each configuration, a robot at its goal drops to the bottom) take their motion
// with the least lone cost to go; one whose better motion is blocked by an idle robot asks
// it to move (priority inheritance) and waits meanwhile, claiming the cells it wants so that
// robots decided after it do not drive into them (a robot here cannot vacate a cell in the
// tick it leaves it, unlike PIBT's agents).
//
// Cost: per configuration generated O(robots * motions * cells of a leg) time; memory per
// configuration kept: 8 bytes per robot twice (its slots and its key in the explored set),
// 4 per robot of priority and 4 per decider, plus 12 bytes per constraint node grown
// (freed when the configuration is dropped). Single-threaded.
#pragma once

#include <vector>

#include "planning_host/fleet/fleet_planner.hpp"

namespace rig::planning::fleet {

// The first plan LaCAM finds (options.max_configs, options.seed), not improved. Errors: as
// plan_prioritised's for bad tasks; "no plan exists" after searching every configuration;
// a limit message when max_configs was reached first. high_level_nodes counts the
// configurations generated.
FleetResult plan_configurations(SpaceTimeSearch& search, const std::vector<RobotTask>& tasks,
                                const FleetOptions& options = {});

}  // namespace rig::planning::fleet
