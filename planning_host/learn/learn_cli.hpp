// learn_cli: the `planning_host learn` subcommand.
//
//   planning_host learn --domain D.pddl --problem P.pddl [--goal "(...)" | --goal "puton(B D)"]
//                       [--save-domain OUT.pddl] [--exhaustive] [--no-complete]
//   planning_host learn [--world FILE] --goal "puton(B D)" [--trace-json FILE]
//                       [--save-rules FILE] [--load-rules FILE] [--criterion simplest|order]
//                       [--exhaustive] [--no-generalise] [--help]
//
// argv[0] is the subcommand's own name ("learn"); options start at argv[1], so the
// dispatcher calls learn_main(argc - 1, argv + 1). Prints the hypotheses, every
// experiment and its outcome, the adopted preconditions and the generalised rule.
// With --domain: the PDDL learner (strips_learner.hpp) on the domain's simulated world, or
// with a goal in the paper's notation the §3.2 learner on it (paper_executor.hpp).
// With --load-rules it learns nothing: it plans the goal with the PSS core and the loaded
// rules and runs the plan on the simulated world.
// Returns 0 when the goal was reached and every failure explained, 1 when learning
// failed, 2 on bad usage or input (one-line reason on stderr).
#pragma once

#include <string>
#include <vector>

namespace rig::learn {

int learn_main(int argc, char** argv);

// The same for planning_host's subcommand table (planning_host/main.cpp): `args` are the
// arguments after the word `learn`.
int run_learn_command(const std::vector<std::string>& args);

}  // namespace rig::learn
