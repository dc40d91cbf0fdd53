// pddl_worlds: seeded problem families for the PDDL domains in domains/ — the tests'
// training and held-out problems and the benchmark's growing object counts.
//
//   blocks    n blocks in random stacks; goal: a random other arrangement (on-facts)
//   gripper   n balls spread over rooma/roomb, two grippers; goal: every ball in the
//             other room
//   keys      a corridor of rooms r0..r(k-1), door di between ri and ri+1 locked, key ki
//             (opens di) lying in a room before di; goal: the robot in the last room
//   workshop  parts at random machines; goal: every part done and one part moved
// `objects` is the whole problem's object count; each family rounds it to its shape.
#pragma once

#include <string>
#include <vector>

#include "strips/pddl.hpp"

namespace rig::learn {

// The oracle of the tests and the benchmark: on every state reachable in the true world
// from the problem's initial state (breadth first, at most max_states), each ground action
// is applicable under `learned` exactly when it is under `truth`. `mismatch` is "" when
// they agree, else the first action and state where they differ; `states` = compared.
struct ApplicabilityCheck {
  int states = 0;
  std::string mismatch;
};
ApplicabilityCheck compare_applicability(const pddl::Domain& truth, const pddl::Domain& learned,
                                         const pddl::Problem& problem, int max_states = 20000);

// Families: "blocks", "gripper", "keys", "workshop". Deterministic in (objects, seed).
pddl::Problem make_pddl_problem(const std::string& family, int objects, unsigned seed);
const std::vector<std::string>& pddl_families();

}  // namespace rig::learn
