#include "planning_host/learn/bench/run.hpp"

#include <chrono>
#include <set>
#include <stdexcept>

#include "strips/strips.hpp"

namespace rig::learn::bench {

std::string bench_domains_dir() { return RIG_LEARN_BENCH_DOMAINS_DIR; }

pddl::Domain load_bench_domain(const std::string& name) {
  auto r = pddl::load_domain(bench_domains_dir() + "/" + name + ".pddl");
  if (auto* e = std::get_if<pddl::ParseError>(&r)) throw std::runtime_error(e->to_string());
  return std::get<pddl::Domain>(r);
}

pddl::Problem load_bench_problem(const std::string& file_stem, const pddl::Domain& d) {
  auto r = pddl::load_problem(bench_domains_dir() + "/" + file_stem + ".pddl", d);
  if (auto* e = std::get_if<pddl::ParseError>(&r)) throw std::runtime_error(e->to_string());
  return std::get<pddl::Problem>(r);
}

RunOutcome run_learner(const pddl::Domain& truth, const pddl::Problem& problem, bool exhaustive) {
  const auto t0 = std::chrono::steady_clock::now();
  const strips::Task task(truth.without_preconditions(), problem);
  strips::World world(task, truth, task.make_state(problem.init));
  strips::SimulatedActionExecutor ex(world);
  StripsLearnOptions opt;
  opt.exhaustive = exhaustive;
  StripsLearner learner(task, ex, nullptr, opt);
  const StripsLearnResult r = learner.learn(task.ground_all(problem.goal));
  RunOutcome out;
  out.status = r.status;
  out.consistent = r.consistent;
  out.stats = r.stats;
  if (ex.tried() != r.stats.primitives) throw std::logic_error("primitive count differs from the world's");
  std::set<std::string> final_atoms;
  for (const auto& a : task.atoms_of(world.state())) final_atoms.insert(a.to_string());
  out.goal_in_world = goal_holds(problem.goal, final_atoms);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.check = check_models(truth, r.learned, problem);
  return out;
}

}  // namespace rig::learn::bench
