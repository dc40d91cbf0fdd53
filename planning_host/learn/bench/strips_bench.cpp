// strips_bench (issue 28.2): the classic STRIPS domains of bench/domains, two problems each
// and seeded random ones from bench/generators, learned by the learner and by the exhaustive
// baseline in the same run; each judged by the independent checker (bench/checker.hpp).
//   strips_bench [--seeds N] [--sizes A..B] [--out FILE]     (default: 3 seeds, sizes 1..2)
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "planning_host/learn/bench/generators.hpp"
#include "planning_host/learn/bench/run.hpp"

using namespace rig::learn;
using namespace rig::learn::bench;
namespace pddl = rig::pddl;

namespace {

std::string verdict(const RunOutcome& o) {
  if (!o.consistent) return "INCONSISTENT";
  return o.status == GoalStatus::Reached ? (o.goal_in_world ? "reached" : "CLAIMED") : to_string(o.status);
}

struct Totals {
  int problems = 0, plan_exists = 0, reached = 0, base_reached = 0, safe = 0, base_safe = 0, exact = 0, base_exact = 0;
  long experiments = 0, base_experiments = 0, primitives = 0, base_primitives = 0;
  double seconds = 0, base_seconds = 0;
};

}  // namespace

int main(int argc, char** argv) {
  int seeds = 3, size_lo = 1, size_hi = 2;
  std::string out_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seeds" && i + 1 < argc) seeds = std::stoi(argv[++i]);
    else if (a == "--sizes" && i + 1 < argc) {
      const std::string v = argv[++i];
      const auto dots = v.find("..");
      size_lo = std::stoi(v.substr(0, dots));
      size_hi = dots == std::string::npos ? size_lo : std::stoi(v.substr(dots + 2));
    } else if (a == "--out" && i + 1 < argc) out_path = argv[++i];
    else {
      std::cerr << "usage: strips_bench [--seeds N] [--sizes A..B] [--out FILE]\n";
      return 2;
    }
  }
  std::ostringstream md;
  md << "# STRIPS benchmark (issue 28.2)\n\n"
     << "Command: `strips_bench --seeds " << seeds << " --sizes " << size_lo << ".." << size_hi << "`. "
     << "Per problem: the learner and the exhaustive baseline (every hypothesis verified, every\n"
     << "candidate literal tested by its own experiment) in the same run, on the simulated true world;\n"
     << "then the independent checker (bench/checker.cpp: its own grounding, string-set states, breadth\n"
     << "first over the TRUE domain) compares the learned applicability with the true one on every\n"
     << "reachable state. plan = a plan exists in the true domain (checker); unsafe = (state, action)\n"
     << "pairs where the learned model allows what the true one refuses; missed = the true one allows,\n"
     << "the learned refuses (safe but stricter); exp = experiments (verifications + tests + probes +\n"
     << "goal attempts); prim = ground actions tried on the world.\n\n"
     << "| domain | problem | plan | states | learner | exp | prim | unsafe | missed | s | baseline | exp | prim | unsafe | missed | s | exp ratio |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  std::vector<std::pair<std::string, Totals>> per_domain;
  Totals all;
  for (const auto& d : bench_domains()) {
    const pddl::Domain truth = load_bench_domain(d);
    std::vector<pddl::Problem> problems = {load_bench_problem(d + "-p1", truth), load_bench_problem(d + "-p2", truth)};
    for (int size = size_lo; size <= size_hi; ++size)
      for (int s = 1; s <= seeds; ++s) problems.push_back(generate(d, size, static_cast<unsigned>(1000 * size + s)));
    Totals t;
    for (const auto& p : problems) {
      std::cerr << d << " " << p.name << " ..." << std::flush;
      const RunOutcome a = run_learner(truth, p, false);
      const RunOutcome b = run_learner(truth, p, true);
      std::cerr << " " << verdict(a) << " / " << verdict(b) << "\n";
      const double ratio = b.stats.experiments() ? double(a.stats.experiments()) / b.stats.experiments() : 0;
      md << "| " << d << " | " << p.name << " | " << (a.check.goal_reachable ? "yes" : "no") << " | "
         << a.check.states << (a.check.complete ? "" : "+") << " | " << verdict(a) << " | " << a.stats.experiments()
         << " | " << a.stats.primitives << " | " << a.check.unsafe << " | " << a.check.missed << " | " << std::fixed
         << std::setprecision(2) << a.seconds << " | " << verdict(b) << " | " << b.stats.experiments() << " | "
         << b.stats.primitives << " | " << b.check.unsafe << " | " << b.check.missed << " | " << b.seconds << " | "
         << ratio << " |\n";
      if (a.check.unsafe) md << "|  | first unsafe: " << a.check.first_unsafe << " |||||||||||||||||\n";
      ++t.problems;
      t.plan_exists += a.check.goal_reachable;
      t.reached += a.status == GoalStatus::Reached && a.goal_in_world;
      t.base_reached += b.status == GoalStatus::Reached && b.goal_in_world;
      t.safe += a.check.unsafe == 0;
      t.base_safe += b.check.unsafe == 0;
      t.exact += a.check.unsafe == 0 && a.check.missed == 0;
      t.base_exact += b.check.unsafe == 0 && b.check.missed == 0;
      t.experiments += a.stats.experiments();
      t.base_experiments += b.stats.experiments();
      t.primitives += a.stats.primitives;
      t.base_primitives += b.stats.primitives;
      t.seconds += a.seconds;
      t.base_seconds += b.seconds;
    }
    per_domain.emplace_back(d, t);
    all.problems += t.problems;
    all.plan_exists += t.plan_exists;
    all.reached += t.reached;
    all.base_reached += t.base_reached;
    all.safe += t.safe;
    all.base_safe += t.base_safe;
    all.exact += t.exact;
    all.base_exact += t.base_exact;
    all.experiments += t.experiments;
    all.base_experiments += t.base_experiments;
    all.primitives += t.primitives;
    all.base_primitives += t.base_primitives;
    all.seconds += t.seconds;
    all.base_seconds += t.base_seconds;
  }
  per_domain.emplace_back("all", all);
  md << "\n## Per domain\n\n"
     << "| domain | problems | plan exists | goal reached (learner / baseline) | safe on every reachable state | exact | experiments (learner / baseline, ratio) | primitives (learner / baseline) | seconds |\n"
     << "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [d, t] : per_domain) {
    md << "| " << d << " | " << t.problems << " | " << t.plan_exists << " | " << t.reached << " / " << t.base_reached
       << " | " << t.safe << " / " << t.base_safe << " | " << t.exact << " / " << t.base_exact << " | "
       << t.experiments << " / " << t.base_experiments << " (" << std::fixed << std::setprecision(2)
       << (t.base_experiments ? double(t.experiments) / t.base_experiments : 0) << ") | " << t.primitives << " / "
       << t.base_primitives << " | " << t.seconds << " / " << t.base_seconds << " |\n";
  }
  std::cout << md.str();
  if (!out_path.empty()) {
    std::ofstream f(out_path);
    f << md.str();
  }
  return 0;
}
