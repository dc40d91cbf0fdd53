// learn_bench: experiments needed to learn the general puton rule on worlds of 3..10
// blocks (bench_worlds.hpp), for the learner (contradictions pruned, simplest
// verification first, one repeat per constant and per argument) against the exhaustive
// baseline (every hypothesis with a plan is tried, contradictions included; every other
// object and every other argument is repeated). Counts, not times: experiments are what
// a real arm pays for. Prints the table and writes it to a file.
//
// usage: learn_bench [--out FILE]   (default: learn_bench.md in the working directory)
#include <fstream>
#include <iostream>
#include <sstream>

#include "planning_host/learn/bench_worlds.hpp"
#include "planning_host/learn/learner.hpp"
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

}  // namespace

int main(int argc, char** argv) {
  std::string out_path = "learn_bench.md";
  CLI::App app{"", "learn_bench"};
  rig::cli::configure(app,
                      "usage: learn_bench [--out FILE]\n"
                      "Experiments to learn puton(M N): ∀X ~(ON X M) ∧ ∀Y ~(ON Y N) on 3..10 blocks,\n"
                      "learner vs exhaustive baseline; prints the table and writes it to FILE.\n",
                      "");
  app.add_option("--out", out_path, "the table's file (default learn_bench.md)")->type_name("FILE");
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
