// run: one benchmark problem learned by the learner (or the exhaustive baseline) on the
// simulated true world, then judged by the independent checker (checker.hpp).
#pragma once

#include <string>

#include "planning_host/learn/bench/checker.hpp"
#include "planning_host/learn/strips_learner.hpp"

namespace rig::learn::bench {

struct RunOutcome {
  GoalStatus status = GoalStatus::Reached;
  bool consistent = true;
  bool goal_in_world = false;  // the goal holds in the world's own final state (checker's evaluation)
  StripsLearnStats stats;
  CheckReport check;
  double seconds = 0;
};

// Directory of the benchmark's domain files (bench/domains).
std::string bench_domains_dir();
pddl::Domain load_bench_domain(const std::string& name);
pddl::Problem load_bench_problem(const std::string& file_stem, const pddl::Domain& d);  // "gripper-p1"

RunOutcome run_learner(const pddl::Domain& truth, const pddl::Problem& problem, bool exhaustive);

}  // namespace rig::learn::bench
