// fuzz_pddl: the PDDL reader (strips/pddl.cpp) on arbitrary text, and what
// an accepted domain and problem drive: grounding, the true world, a few steps of the
// learner. Input: a domain, optionally followed by a line ";;problem" and a problem.
// Oracle: errors name "fuzz.pddl" or "fuzz-problem.pddl" with a line >= 1 and a message;
// an accepted domain and problem print (to_pddl) as text that reads back equal; a failed
// action leaves the world unchanged; the learner keeps every true precondition literal of
// the actions it saw succeed (safety) and never claims more primitives than the world saw.
#include <string>

#include "fuzz/fuzz_input.hpp"
#include "planning_host/learn/strips_learner.hpp"

using namespace rig;
using namespace rig::learn;
using rig::pddl::ParseError;

namespace {

void check_error(const ParseError& e, const char* file) {
  RIG_FUZZ_CHECK(e.file == file && e.line >= 1 && e.column >= 1 && !e.message.empty());
}

// Grounding grows as objects^arity: keep what the harness builds small.
bool small_enough(const pddl::Domain& d, const pddl::Problem& p) {
  const std::size_t objects = d.constants.size() + p.objects.size();
  if (objects > 6) return false;
  for (const auto& pr : d.predicates)
    if (pr.params.size() > 3) return false;
  for (const auto& a : d.actions)
    if (a.params.size() > 3) return false;
  return d.actions.size() <= 6 && d.predicates.size() <= 8;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto split = text.find("\n;;problem\n");
  const std::string_view domain_text = text.substr(0, split);
  auto parsed = pddl::parse_domain(domain_text, "fuzz.pddl");
  if (auto* e = std::get_if<ParseError>(&parsed)) {
    check_error(*e, "fuzz.pddl");
    return 0;
  }
  const auto& domain = std::get<pddl::Domain>(parsed);
  auto again = pddl::parse_domain(pddl::to_pddl(domain), "fuzz.pddl");
  RIG_FUZZ_CHECK(std::holds_alternative<pddl::Domain>(again) && std::get<pddl::Domain>(again) == domain);
  if (split == std::string_view::npos) return 0;
  auto problem = pddl::parse_problem(text.substr(split + 11), "fuzz-problem.pddl", domain);
  if (auto* e = std::get_if<ParseError>(&problem)) {
    check_error(*e, "fuzz-problem.pddl");
    return 0;
  }
  const auto& p = std::get<pddl::Problem>(problem);
  auto p_again = pddl::parse_problem(pddl::to_pddl(p), "fuzz-problem.pddl", domain);
  RIG_FUZZ_CHECK(std::holds_alternative<pddl::Problem>(p_again) && std::get<pddl::Problem>(p_again) == p);
  if (!small_enough(domain, p) || strips::Task::ground_atom_count(domain, p) > strips::kMaxAtoms) return 0;

  const strips::Task task(domain.without_preconditions(), p);
  if (task.actions().size() > 300) return 0;
  strips::World world(task, domain, task.make_state(p.init));
  for (int g = 0; g < static_cast<int>(task.actions().size()); ++g) {
    const strips::State before = world.state();
    if (!world.execute(g)) RIG_FUZZ_CHECK(world.state() == before);
  }
  strips::World fresh(task, domain, task.make_state(p.init));
  strips::SimulatedActionExecutor ex(fresh);
  StripsLearnOptions opt;
  opt.max_experiments = 6;
  opt.experiment_limits = {200, 0};
  opt.goal_limits = {500, 2};
  StripsLearner learner(task, ex, nullptr, opt);
  const auto r = learner.learn(task.ground_all(p.goal));
  RIG_FUZZ_CHECK(r.stats.primitives == ex.tried());
  for (std::size_t a = 0; a < domain.actions.size(); ++a) {
    if (!r.findings[a].ever_succeeded) continue;
    const auto& kept = r.learned.actions[a].precondition;
    for (const auto& lit : domain.actions[a].precondition)
      RIG_FUZZ_CHECK(std::find(kept.begin(), kept.end(), lit) != kept.end());
  }
  return 0;
}
