// checker: the benchmark's INDEPENDENT oracle (issue 28.2). It shares nothing with the
// learner's bookkeeping or with strips/ (grounding, states, models, search): from the parsed
// domains and problem (pddl.hpp's data only) it grounds every action itself over the
// problem's objects, keeps states as sorted sets of ground-atom strings, walks every state
// reachable in the TRUE domain breadth first, and on each evaluates every ground action's
// precondition under the true and under the learned domain.
//   unsafe  learned applicable, truly not: a plan from the learned model could fail
//   missed  truly applicable, learned not: the model is safe but stricter than the truth
// It also says whether the goal is reachable at all in the true domain (a plan exists).
#pragma once

#include <set>
#include <string>
#include <vector>

#include "strips/pddl.hpp"

namespace rig::learn::bench {

struct CheckReport {
  long states = 0;          // reachable states compared
  bool complete = true;     // false: stopped at max_states
  bool goal_reachable = false;
  long pairs = 0;           // (state, ground action) pairs evaluated
  long truly_applicable = 0;
  long unsafe = 0;
  long missed = 0;
  std::string first_unsafe;  // "(action args) in {state}" or ""
  std::string first_missed;
};

CheckReport check_models(const pddl::Domain& truth, const pddl::Domain& learned, const pddl::Problem& problem,
                         long max_states = 200000);

// Whether every literal of `goal` holds in the set of ground atoms `atoms` ("(on a b)").
bool goal_holds(const std::vector<pddl::Literal>& goal, const std::set<std::string>& atoms);

}  // namespace rig::learn::bench
