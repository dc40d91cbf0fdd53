#include "planning_host/learn/learn_cli.hpp"

#include <algorithm>
#include <fstream>
#include <iostream>
#include <string>
#include <variant>

#include "planning_host/learn/blocks_domain.hpp"
#include "planning_host/learn/learner.hpp"
#include "util/cli.hpp"

namespace rig::learn {

namespace {

const char* const kDescription =
    "usage: planning_host learn [--world FILE] --goal \"puton(B D)\" [--trace-json FILE]\n"
    "                           [--save-rules FILE] [--load-rules FILE]\n"
    "                           [--criterion simplest|order] [--exhaustive] [--no-generalise]\n"
    "\n"
    "Learns the missing applicability conditions of liftup/release by experiment on a\n"
    "simulated blocks world (PAPER.md §3.2) and generalises them to a rule.\n";
const char* const kFooter = "exit: 0 learned, 1 learning failed, 2 bad usage or input\n";
constexpr int kBadUsage = 2;

int fail(const std::string& why) {
  std::cerr << "planning_host learn: " << why << "\n";
  return kBadUsage;
}

struct LearnCliOptions {
  std::string world_path, goal_text, trace_path, save_path, load_path;
  LearnOptions learn;
};

cli::ValueForm<Criterion> criterion_form() {
  return {"C", "simplest or order", [](const std::string& t) -> std::optional<Criterion> {
            if (t == "simplest") return Criterion::SimplestVerification;
            if (t == "order") return Criterion::GenerationOrder;
            return std::nullopt;
          }};
}

void add_learn_options(CLI::App& app, LearnCliOptions& o) {
  cli::configure(app, kDescription, kFooter);
  app.add_option("--world", o.world_path,
                 "world file (format: planning_host/learn/world.hpp);\n"
                 "default: the paper's Fig. 4 (AT B 1) (ON A B) (AT D 2) (ON C D)")
      ->type_name("FILE");
  app.add_option("--goal", o.goal_text, "actions to reach, e.g. \"puton(B D)\" or \"liftup(A) liftup(C)\"")
      ->type_name("TEXT")->required();
  app.add_option("--trace-json", o.trace_path, "also write the trace as JSON events (planning_host/learn/TRACE.md)")
      ->type_name("FILE");
  app.add_option("--save-rules", o.save_path, "write the learned rules (readable, loadable)")->type_name("FILE");
  app.add_option("--load-rules", o.load_path,
                 "do not learn: load rules, check the goal's primitives against\n"
                 "the world's state, plan the puton goals with the PSS core and\n"
                 "these rules, and run that plan on the simulated world")
      ->type_name("FILE");
  cli::add_converted(app, "--criterion", o.learn.criterion, criterion_form(),
                     "ranking of hypotheses: simplest (default) or order");
  app.add_flag_callback("--exhaustive", [&o] {
    o.learn.prune_contradictions = false;
    o.learn.exhaustive_generalisation = true;
  }, "baseline: try contradictions too, repeat with every object");
  app.add_flag_callback("--no-generalise", [&o] { o.learn.generalise = false; },
                        "stop after the goal (no repeats with other objects)");
}

}  // namespace

int learn_main(int argc, char** argv) {
  LearnCliOptions o;
  CLI::App app{"", "planning_host learn"};
  add_learn_options(app, o);
  if (const auto status = cli::parse(app, argc, argv, kBadUsage)) return *status;

  auto spec = o.world_path.empty() ? parse_world(kFig4WorldText, "<fig4>") : load_world(o.world_path);
  if (const auto* e = std::get_if<ParseError>(&spec)) return fail(e->to_string());
  auto goal = parse_goal(o.goal_text);
  if (const auto* e = std::get_if<ParseError>(&goal)) {
    ParseError named = *e;
    named.file = "--goal";
    return fail(named.to_string());
  }
  const auto& actions = std::get<std::vector<Action>>(goal);
  const auto& world_spec = std::get<WorldSpec>(spec);
  for (const auto& act : actions)
    for (const auto& obj : act.args)
      if (std::find(world_spec.blocks.begin(), world_spec.blocks.end(), obj) == world_spec.blocks.end() &&
          std::find(world_spec.places.begin(), world_spec.places.end(), obj) == world_spec.places.end())
        return fail("--goal: '" + obj + "' in " + act.to_string() + " is not an object of the world");

  if (!o.load_path.empty()) {
    auto loaded = RuleSet::load(o.load_path);
    if (const auto* e = std::get_if<ParseError>(&loaded)) return fail(e->to_string());
    const auto& rules = std::get<RuleSet>(loaded);
    std::cout << rules.to_text();
    const State& s = world_spec.initial;
    std::cout << "state " << s.to_string() << "\n";
    BlocksDomain::Goal goal_facts;
    for (const auto& act : actions) {
      std::cout << rules.describe(act) << "\n";
      for (const auto& p : act.expansion()) {
        const auto v = rules.violations(p.kind, p.arg, s);
        std::cout << "  " << p.to_string() << ": "
                  << (v.empty() ? "applicable" : "not applicable, because of");
        for (const auto& f : v) std::cout << " " << f.to_string();
        std::cout << "\n";
      }
      if (act.name == "puton") {
        const bool onto_place = std::find(world_spec.places.begin(), world_spec.places.end(), act.args[1]) !=
                                world_spec.places.end();
        goal_facts.push_back({onto_place ? Rel::At : Rel::On, act.args[0], act.args[1]});
      }
    }
    if (goal_facts.empty()) return 0;
    // The planner's use of the rules: the PSS core plans the puton facts with them, and
    // the plan is run on the simulated world.
    const BlocksPlan plan = plan_blocks({rules, world_spec.blocks, world_spec.places}, s, goal_facts);
    if (!plan.found) {
      std::cout << "PSS: no plan within the step limit (" << plan.pss_steps << " steps)\n";
      return 1;
    }
    std::cout << "PSS plan (" << plan.pss_steps << " PSS steps):";
    for (const auto& p : plan.steps) std::cout << " " << p.to_string();
    std::cout << "\n";
    BlocksWorld world(world_spec);
    std::size_t done = 0;
    while (done < plan.steps.size() && world.execute(plan.steps[done])) ++done;
    const bool reached = BlocksDomain::contains(world.state(), goal_facts);
    std::cout << "executed " << done << " of " << plan.steps.size() << " primitives on the world; goal "
              << (reached ? "reached" : "NOT reached") << ": " << world.state().to_string() << "\n";
    return reached ? 0 : 1;
  }

  BlocksWorld world(world_spec);
  SimulatedExecutor executor(world);
  TextTrace text(std::cout);
  RecordingTrace recording;
  TeeTrace tee(&text, o.trace_path.empty() ? nullptr : &recording);
  Learner learner(executor, &tee, o.learn);
  const LearnResult result = learner.learn(actions);

  if (!o.trace_path.empty()) {
    std::ofstream out(o.trace_path);
    if (!out) return fail("cannot write trace file '" + o.trace_path + "'");
    recording.write_json(out);
  }
  if (!o.save_path.empty()) {
    std::ofstream out(o.save_path);
    if (!out) return fail("cannot write rules file '" + o.save_path + "'");
    out << result.rules.to_text();
  }
  return result.goal_achieved && result.all_failures_explained ? 0 : 1;
}

int run_learn_command(const std::vector<std::string>& args) {
  std::vector<std::string> owned{"learn"};
  owned.insert(owned.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : owned) argv.push_back(a.data());
  argv.push_back(nullptr);
  return learn_main(static_cast<int>(owned.size()), argv.data());
}

}  // namespace rig::learn
