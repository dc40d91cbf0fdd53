// learn_bench: experiments needed to learn the general puton rule on worlds of 3..10
// blocks (bench_worlds.hpp), for the learner (contradictions pruned, simplest
// verification first, one repeat per constant and per argument) against the exhaustive
// baseline (every hypothesis with a plan is tried, contradictions included; every other
// object and every other argument is repeated). Counts, not times: experiments are what
// a real arm pays for. Prints the table and writes it to a file.
//
// usage: learn_bench [--out FILE]   (default: learn_bench.md in the working directory)
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "planning_host/learn/bench_worlds.hpp"
#include "planning_host/learn/learner.hpp"
#include "planning_host/learn/pddl_worlds.hpp"
#include "planning_host/learn/strips_learner.hpp"
#include "util/cli.hpp"

namespace {

struct Row {
  rig::learn::LearnStats stats;
  bool general = false;
};

Row run(const rig::learn::BenchWorld& w, const rig::learn::LearnOptions& opt) {
  rig::learn::BlocksWorld world(w.spec);
  rig::learn::SimulatedExecutor ex(world);
  rig::learn::Learner learner(ex, nullptr, opt);
  const auto result = learner.learn(w.goal);
  return {result.stats, result.goal_achieved && rig::learn::is_general_puton_rule(result.rules)};
}

struct PddlRow {
  rig::learn::StripsLearnStats stats;
  bool learned = false;  // goal reached and the learned domain applies exactly like the true one
};

PddlRow run_pddl(const rig::pddl::Domain& truth, const rig::pddl::Problem& problem, bool exhaustive) {
  namespace strips = rig::strips;
  const strips::Task task(truth.without_preconditions(), problem);
  strips::World world(task, truth, task.make_state(problem.init));
  strips::SimulatedActionExecutor ex(world);
  rig::learn::StripsLearnOptions opt;
  opt.exhaustive = exhaustive;
  rig::learn::StripsLearner learner(task, ex, nullptr, opt);
  const auto r = learner.learn(task.ground_all(problem.goal));
  const bool same = rig::learn::compare_applicability(truth, r.learned, problem, 5000).mismatch.empty();
  return {r.stats, r.goal_achieved && r.consistent && same};
}

// The PDDL families (domains/*.pddl, problems from pddl_worlds.hpp) at 4..10 objects.
void pddl_tables(const std::string& domains_dir, std::ostream& table, bool& all_ok) {
  double worst_at_largest = 0.0;  // learner/baseline at each family's largest problem
  table << "\n## PDDL domains (issue 11): experiments until the true model is learned\n\n"
        << "experiments = hypothesis verifications + tests of single literals + probes; primitives = ground\n"
        << "actions tried on the simulated world. \"learned\" = goal reached and, on every reachable state\n"
        << "(up to 5000), the learned preconditions admit exactly the actions the true ones do. Baseline\n"
        << "(same run): every hypothesis of a failure verified, every candidate literal of every action\n"
        << "tested with its own experiment (no exclusion by what successful actions showed). The\n"
        << "learner verifies the candidates one plan makes true together in one experiment, keeps\n"
        << "plans off bindings a fixed literal (equality, static predicate) rules out, and completes\n"
        << "the model by group tests with binary splitting (strips_learner.hpp).\n\n"
        << "| domain | objects | learner exp | verif | tests | learner prims | baseline exp | baseline prims | "
           "learner/baseline | learned (learner/baseline) |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& family : rig::learn::pddl_families()) {
    auto d = rig::pddl::load_domain(domains_dir + "/" + family + ".pddl");
    if (const auto* e = std::get_if<rig::learn::ParseError>(&d)) {
      std::cerr << "learn_bench: " << e->to_string() << "\n";
      all_ok = false;
      continue;
    }
    const auto& truth = std::get<rig::pddl::Domain>(d);
    std::size_t last_size = 0;
    double last_ratio = 1.0;
    for (int n = 4; n <= 10; n += 2) {
      const auto problem = rig::learn::make_pddl_problem(family, n, 1);
      if (problem.objects.size() == last_size) continue;  // the family rounded n to the same shape
      last_size = problem.objects.size();
      const PddlRow a = run_pddl(truth, problem, false);
      const PddlRow b = run_pddl(truth, problem, true);
      all_ok = all_ok && a.learned;
      char ratio[16];
      std::snprintf(ratio, sizeof ratio, "%.2f",
                    b.stats.experiments() ? double(a.stats.experiments()) / b.stats.experiments() : 0.0);
      table << "| " << family << " | " << problem.objects.size() << " | " << a.stats.experiments() << " | "
            << a.stats.verifications << " | " << a.stats.tests << " | " << a.stats.primitives << " | "
            << b.stats.experiments() << " | " << b.stats.primitives << " | " << ratio << " | "
            << (a.learned ? "yes" : "NO") << "/" << (b.learned ? "yes" : "NO") << " |\n";
      std::cout << family << " " << n << " done\n" << std::flush;
      last_ratio = b.stats.experiments() ? double(a.stats.experiments()) / b.stats.experiments() : 1.0;
    }
    worst_at_largest = std::max(worst_at_largest, last_ratio);
  }
  char worst[16];
  std::snprintf(worst, sizeof worst, "%.2f", worst_at_largest);
  table << "\nTarget (issue 11): at most a third of the baseline's experiments at the largest size: worst ratio "
        << worst << ", " << (worst_at_largest <= 1.0 / 3.0 ? "met" : "NOT met") << ".\n";
}

}  // namespace

int main(int argc, char** argv) {
  std::string out_path = "learn_bench.md";
  std::string domains_dir = RIG_LEARN_DOMAINS_DIR;
  CLI::App app{"", "learn_bench"};
  rig::cli::configure(app,
                      "usage: learn_bench [--out FILE]\n"
                      "Experiments to learn puton(M N): ∀X ~(ON X M) ∧ ∀Y ~(ON Y N) on 3..10 blocks,\n"
                      "learner vs exhaustive baseline; prints the table and writes it to FILE.\n",
                      "");
  app.add_option("--out", out_path, "the table's file (default learn_bench.md)")->type_name("FILE");
  app.add_option("--domains", domains_dir, "the PDDL domains (default: the source tree's)")->type_name("DIR");
  if (const auto status = rig::cli::parse(app, argc, argv, 2)) return *status;
  rig::learn::LearnOptions baseline;
  baseline.prune_contradictions = false;
  baseline.exhaustive_generalisation = true;

  std::ostringstream table;
  table << "# learn_bench: experiments to learn the general puton rule\n\n"
        << "experiments = verification experiments + repeats with other objects; primitives =\n"
        << "every liftup/release tried on the simulated world (goal, setups, experiments).\n\n"
        << "| blocks | goal | learner exp | learner verif | learner repeats | learner prims | "
           "baseline exp | baseline verif | baseline repeats | baseline prims | rule ok (learner/baseline) |\n"
        << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  bool all_ok = true;
  auto row = [&](int n, rig::learn::Layout layout) {
    const auto w = rig::learn::make_bench_world(n, layout);
    const Row a = run(w, {});
    const Row b = run(w, baseline);
    all_ok = all_ok && a.general && b.general;
    table << "| " << n << " | " << w.goal_text << " | " << a.stats.experiments() << " | "
          << a.stats.verifications << " | " << a.stats.repeats << " | " << a.stats.primitives << " | "
          << b.stats.experiments() << " | " << b.stats.verifications << " | " << b.stats.repeats << " | "
          << b.stats.primitives << " | " << (a.general ? "yes" : "NO") << "/" << (b.general ? "yes" : "NO")
          << " |\n";
  };
  for (int n = 3; n <= 10; ++n) row(n, rig::learn::Layout::Flat);
  table << "\nTall stacks (further blocks stacked on A and C; experiments nest):\n\n"
        << "| blocks | goal | learner exp | learner verif | learner repeats | learner prims | "
           "baseline exp | baseline verif | baseline repeats | baseline prims | rule ok (learner/baseline) |\n"
        << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (int n = 4; n <= 10; ++n) row(n, rig::learn::Layout::Tall);
  pddl_tables(domains_dir, table, all_ok);
  std::cout << table.str();
  std::ofstream out(out_path);
  if (!out) {
    std::cerr << "learn_bench: cannot write '" << out_path << "'\n";
    return 2;
  }
  out << table.str();
  std::cout << "written to " << out_path << "\n";
  return all_ok ? 0 : 1;
}
