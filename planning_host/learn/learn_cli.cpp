#include "planning_host/learn/learn_cli.hpp"

#include <algorithm>
#include <fstream>
#include <iostream>
#include <string>
#include <variant>

#include "planning_host/learn/blocks_domain.hpp"
#include "planning_host/learn/learner.hpp"

namespace rig::learn {

namespace {

const char* const kUsage =
    "usage: planning_host learn [--world FILE] --goal \"puton(B D)\" [--trace-json FILE]\n"
    "                           [--save-rules FILE] [--load-rules FILE]\n"
    "                           [--criterion simplest|order] [--exhaustive] [--no-generalise]\n"
    "\n"
    "Learns the missing applicability conditions of liftup/release by experiment on a\n"
    "simulated blocks world (PAPER.md §3.2) and generalises them to a rule.\n"
    "  --world FILE        world file (format: planning_host/learn/world.hpp);\n"
    "                      default: the paper's Fig. 4 (AT B 1) (ON A B) (AT D 2) (ON C D)\n"
    "  --goal TEXT         actions to reach, e.g. \"puton(B D)\" or \"liftup(A) liftup(C)\"\n"
    "  --trace-json FILE   also write the trace as JSON events (planning_host/learn/TRACE.md)\n"
    "  --save-rules FILE   write the learned rules (readable, loadable)\n"
    "  --load-rules FILE   do not learn: load rules, check the goal's primitives against\n"
    "                      the world's state, plan the puton goals with the PSS core and\n"
    "                      these rules, and run that plan on the simulated world\n"
    "  --criterion C       ranking of hypotheses: simplest (default) or order\n"
    "  --exhaustive        baseline: try contradictions too, repeat with every object\n"
    "  --no-generalise     stop after the goal (no repeats with other objects)\n"
    "exit: 0 learned, 1 learning failed, 2 bad usage or input\n";

int fail(const std::string& why) {
  std::cerr << "planning_host learn: " << why << "\n";
  return 2;
}

}  // namespace

int learn_main(int argc, char** argv) {
  std::string world_path, goal_text, trace_path, save_path, load_path;
  bool have_goal = false;
  LearnOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](std::string& out) {
      if (i + 1 >= argc) return false;
      out = argv[++i];
      return true;
    };
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return 0;
    } else if (a == "--world") {
      if (!value(world_path)) return fail("--world needs a FILE");
    } else if (a == "--goal") {
      if (!value(goal_text)) return fail("--goal needs an action, e.g. \"puton(B D)\"");
      have_goal = true;
    } else if (a == "--trace-json") {
      if (!value(trace_path)) return fail("--trace-json needs a FILE");
    } else if (a == "--save-rules") {
      if (!value(save_path)) return fail("--save-rules needs a FILE");
    } else if (a == "--load-rules") {
      if (!value(load_path)) return fail("--load-rules needs a FILE");
    } else if (a == "--criterion") {
      std::string c;
      if (!value(c)) return fail("--criterion needs simplest or order");
      if (c == "simplest") options.criterion = Criterion::SimplestVerification;
      else if (c == "order") options.criterion = Criterion::GenerationOrder;
      else return fail("unknown criterion '" + c + "' (simplest or order)");
    } else if (a == "--exhaustive") {
      options.prune_contradictions = false;
      options.exhaustive_generalisation = true;
    } else if (a == "--no-generalise") {
      options.generalise = false;
    } else {
      return fail("unknown argument '" + a + "' (see --help)");
    }
  }
  if (!have_goal) return fail("--goal is required (see --help)");

  auto spec = world_path.empty() ? parse_world(kFig4WorldText, "<fig4>") : load_world(world_path);
  if (const auto* e = std::get_if<ParseError>(&spec)) return fail(e->to_string());
  auto goal = parse_goal(goal_text);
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

  if (!load_path.empty()) {
    auto loaded = RuleSet::load(load_path);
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
  TeeTrace tee(&text, trace_path.empty() ? nullptr : &recording);
  Learner learner(executor, &tee, options);
  const LearnResult result = learner.learn(actions);

  if (!trace_path.empty()) {
    std::ofstream out(trace_path);
    if (!out) return fail("cannot write trace file '" + trace_path + "'");
    recording.write_json(out);
  }
  if (!save_path.empty()) {
    std::ofstream out(save_path);
    if (!out) return fail("cannot write rules file '" + save_path + "'");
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
