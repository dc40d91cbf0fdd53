#include "planning_host/learn/learn_cli.hpp"

#include <algorithm>
#include <fstream>
#include <iostream>
#include <string>
#include <variant>

#include "link/endpoint_loop.hpp"
#include "link/host_link.hpp"
#include "planning_host/learn/blocks_domain.hpp"
#include "planning_host/learn/learner.hpp"
#include "planning_host/learn/link_executor.hpp"
#include "planning_host/learn/paper_executor.hpp"
#include "planning_host/learn/strips_learner.hpp"
#include "util/cli.hpp"

namespace rig::learn {

namespace {

const char* const kDescription =
    "usage: planning_host learn --domain D.pddl --problem P.pddl [--goal \"(...)\"] [--save-domain OUT.pddl]\n"
    "                           [--exhaustive] [--no-complete]\n"
    "                           [--link IFACE [--node N] [--journal FILE]]\n"
    "       planning_host learn [--world FILE] --goal \"puton(B D)\" [--trace-json FILE]\n"
    "                           [--save-rules FILE] [--load-rules FILE]\n"
    "                           [--criterion simplest|order] [--exhaustive] [--no-generalise]\n"
    "\n"
    "Learns preconditions by experiment (PAPER.md §3.2). With --domain, the true PDDL domain\n"
    "drives a simulated world and the learner is given it with every precondition removed;\n"
    "it prints every hypothesis, experiment and proof, the safe learned preconditions and what\n"
    "is still uncertain. A goal in the paper's notation (\"puton(B D)\") on the §3.2 domain\n"
    "runs the paper's learner instead. Without --domain: the built-in §3.2 blocks world.\n"
    "With --link, every primitive is executed by the arm of the control host on IFACE\n"
    "(control_host learn-world), exactly once, and reported back with the facts it sees.\n"
    "\n"
    "example:\n"
    "  planning_host learn --domain planning_host/learn/domains/gripper.pddl \\\n"
    "      --problem planning_host/learn/domains/gripper-p1.pddl --save-domain learned.pddl\n"
    "  planning_host learn --domain planning_host/learn/domains/paper-blocks.pddl \\\n"
    "      --problem planning_host/learn/domains/fig4.pddl --goal \"puton(B D)\"\n"
    "  planning_host learn --domain planning_host/learn/domains/gripper.pddl \\\n"
    "      --problem planning_host/learn/domains/gripper-p1.pddl --link vcan0 --journal learn.journal\n";
const char* const kFooter =
    "exit: 0 learned (goal reached), 1 learning failed (a failure no STRIPS precondition explains,\n"
    "      or the §3.2 learner's goal missed), 2 bad usage or input; with --domain and a PDDL goal:\n"
    "      3 no plan for the goal exists from the start state (in the true domain or any other the\n"
    "      observations allow), 4 the experiment budget (--max-experiments) is spent, 5 the goal is\n"
    "      unreachable from where the experiments left the world, or undecided within the search limit\n";
constexpr int kBadUsage = 2;

int fail(const std::string& why) {
  std::cerr << "planning_host learn: " << why << "\n";
  return kBadUsage;
}

struct LearnCliOptions {
  std::string world_path, goal_text, trace_path, save_path, load_path;
  std::string domain_path, problem_path, save_domain_path;
  std::string link_iface, journal_path;  // --link: the experiments on the control host's arm
  int node = 1;
  double link_timeout_s = 60.0;
  LearnOptions learn;
  StripsLearnOptions strips;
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
      ->type_name("TEXT");
  app.add_option("--domain", o.domain_path, "true PDDL domain (STRIPS subset: strips/pddl.hpp)")
      ->type_name("FILE");
  app.add_option("--problem", o.problem_path, "PDDL problem: objects, initial state, goal")->type_name("FILE");
  app.add_option("--save-domain", o.save_domain_path, "write the learned domain as PDDL (with --domain)")
      ->type_name("FILE");
  app.add_option("--link", o.link_iface,
                 "with --domain: run the experiments on the arm of the control host on\n"
                 "this SocketCAN interface (control_host learn-world; PROTOCOL.md §13)")
      ->type_name("IFACE");
  cli::add_converted(app, "--node", o.node,
                     cli::number_form<int>("N", "1..15", [](int n) { return n >= 1 && n <= link::kMaxNodeId; }),
                     "with --link: the control host's node id (default 1)");
  app.add_option("--journal", o.journal_path,
                 "with --link: every answered primitive, appended; started again with the\n"
                 "same FILE after being killed, the learner replays it and carries on")
      ->type_name("FILE");
  cli::add_converted(app, "--link-timeout", o.link_timeout_s,
                     cli::number_form<double>("S", "S > 0", [](double v) { return v > 0; }),
                     "with --link: give up when one primitive has no report for S seconds (default 60)");
  cli::add_converted(app, "--max-experiments", o.strips.max_experiments,
                     cli::number_form<int>("N", "N >= 0", [](int n) { return n >= 0; }),
                     "with --domain: the experiment budget (default 2000)");
  app.add_flag_callback("--no-complete", [&o] { o.strips.complete_model = false; },
                        "with --domain: stop after the goal (no tests of uncertain literals)");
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
    o.strips.exhaustive = true;
  }, "baseline: try contradictions too, repeat with every object;\n"
     "with --domain: verify every hypothesis, test every literal");
  app.add_flag_callback("--no-generalise", [&o] { o.learn.generalise = false; },
                        "stop after the goal (no repeats with other objects)");
}

void print_findings(const StripsLearnResult& r) {
  std::cout << "learned preconditions (safe: every literal not excluded by an observation):\n";
  for (std::size_t a = 0; a < r.findings.size(); ++a) {
    const auto& f = r.findings[a];
    std::cout << "  " << f.action << ":";
    for (const auto& l : f.proved) std::cout << " " << l.to_string();
    if (f.proved.empty()) std::cout << " (nothing proved)";
    std::cout << "\n";
    if (!f.uncertain.empty()) {
      std::cout << "    uncertain (kept):";
      for (const auto& l : f.uncertain) std::cout << " " << l.to_string();
      std::cout << "\n";
    }
    if (!f.ever_succeeded) std::cout << "    never seen to succeed\n";
  }
  const auto& s = r.stats;
  if (!r.goal_achieved) {
    std::cout << "goal NOT reached: " << to_string(r.status);
    switch (r.status) {
      case GoalStatus::NoPlan:
        std::cout << " (no plan from the start state even with only the preconditions the failures proved"
                     " needed: none exists in the true domain)";
        break;
      case GoalStatus::DeadEnd: std::cout << " (a plan existed from the start state)"; break;
      case GoalStatus::Budget: std::cout << " (" << s.experiments() << " experiments)"; break;
      default: break;
    }
    std::cout << "; literals still uncertain:";
    bool any = false;
    for (const auto& f : r.findings)
      if (!f.uncertain.empty() || !f.ever_succeeded) {
        any = true;
        std::cout << "\n  " << f.action << ":";
        for (const auto& l : f.uncertain) std::cout << " " << l.to_string();
        if (!f.ever_succeeded) std::cout << " (never seen to succeed)";
      }
    std::cout << (any ? "\n" : " none\n");
  }
  std::cout << "summary: goal " << (r.goal_achieved ? "reached" : "NOT reached") << "; experiments "
            << s.experiments() << " (verifications " << s.verifications << ", tests " << s.tests << ", probes "
            << s.probes << ", goal attempts " << s.attempts << "); primitives " << s.primitives << "; failures " << s.failures << "; hypotheses "
            << s.hypotheses << " (" << s.contradictions << " contradictions)\n";
}

// The end of a §3.2 run: --trace-json and --save-rules written, the exit status.
int finish_paper_run(const LearnCliOptions& o, const RecordingTrace& recording, const LearnResult& result) {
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

// The world the experiments run in: the simulated true world, or with --link the arm of the
// control host over the CAN link (a LinkActionExecutor on a HostLink).
class ExperimentWorld {
 public:
  // nullopt, or the reason it cannot be set up (interface, journal).
  std::optional<std::string> open(const LearnCliOptions& o, const pddl::Domain& truth, const pddl::Problem& problem,
                                  const strips::Task& task) {
    if (o.link_iface.empty()) {
      world_ = std::make_unique<strips::World>(task, truth, task.make_state(problem.init));
      executor_ = std::make_unique<strips::SimulatedActionExecutor>(*world_);
      return std::nullopt;
    }
    const std::uint64_t timeout_us = static_cast<std::uint64_t>(o.link_timeout_s * 1e6);
    auto link_ex = std::make_unique<LinkActionExecutor>(task, [this, timeout_us] {
      if (link_->primitives_sent() != waiting_for_) {
        waiting_for_ = link_->primitives_sent();
        deadline_us_ = link::monotonic_now_us() + timeout_us;
      }
      host_->loop().step(10'000);
      return link::monotonic_now_us() < deadline_us_;
    });
    link_ = link_ex.get();
    host_ = std::make_unique<link::HostLink>(o.link_iface, link::Role::Planner, static_cast<std::uint8_t>(o.node), *link_);
    if (!host_->ok()) return "--link " + host_->error();
    link_->attach(host_->endpoint(), link::monotonic_now_us);
    if (!o.journal_path.empty())
      if (auto err = link_->open_journal(o.journal_path)) return "--journal " + *err;
    executor_ = std::move(link_ex);
    return std::nullopt;
  }
  strips::ActionExecutor& executor() { return *executor_; }
  // One line for the end of the run: how the link did (empty without --link).
  std::string link_summary() const {
    if (!link_) return "";
    return "link: " + std::to_string(link_->primitives_sent()) + " primitives numbered, " +
           std::to_string(link_->replayed()) + " replayed from the journal, " + std::to_string(link_->resends()) +
           " sent again, " + std::to_string(link_->answered_from_log()) + " answered from the control host's memory\n";
  }

 private:
  std::unique_ptr<strips::World> world_;
  std::unique_ptr<strips::ActionExecutor> executor_;
  LinkActionExecutor* link_ = nullptr;
  std::unique_ptr<link::HostLink> host_;
  std::uint32_t waiting_for_ = ~0u;
  std::uint64_t deadline_us_ = 0;
};

// --domain/--problem with a goal in the paper's notation: the §3.2 learner, its world the
// PDDL domain (paper_executor.hpp), simulated or on the arm (--link).
int learn_paper_goal(const LearnCliOptions& o, const pddl::Domain& d, const pddl::Problem& p) {
  auto goal = parse_goal(o.goal_text);
  if (const auto* e = std::get_if<ParseError>(&goal)) {
    ParseError named = *e;
    named.file = "--goal";
    return fail(named.to_string());
  }
  if (strips::Task::ground_atom_count(d, p) > strips::kMaxAtoms) return fail(o.problem_path + ": the problem is too large");
  const strips::Task task(d.without_preconditions(), p);
  ExperimentWorld world;
  strips::ActionExecutor* remote = nullptr;
  if (!o.link_iface.empty()) {
    if (auto err = world.open(o, d, p, task)) return fail(*err);
    remote = &world.executor();
  }
  try {
    auto ex = PaperExecutor::make(d, p, remote);
    if (const auto* why = std::get_if<std::string>(&ex)) return fail(o.domain_path + ": " + *why);
    auto& executor = *std::get<std::unique_ptr<PaperExecutor>>(ex);
    TextTrace text(std::cout);
    RecordingTrace recording;
    TeeTrace tee(&text, o.trace_path.empty() ? nullptr : &recording);
    Learner learner(executor, &tee, o.learn);
    const LearnResult result = learner.learn(std::get<std::vector<Action>>(goal));
    std::cout << world.link_summary();
    return finish_paper_run(o, recording, result);
  } catch (const std::runtime_error& e) {  // the link gave up, or the journal is another run's
    std::cout << std::flush;
    return fail(e.what());
  }
}

int learn_pddl(const LearnCliOptions& o) {
  if (o.problem_path.empty()) return fail("--domain needs --problem");
  auto d = pddl::load_domain(o.domain_path);
  if (const auto* e = std::get_if<ParseError>(&d)) return fail(e->to_string());
  const auto& domain = std::get<pddl::Domain>(d);
  auto p = pddl::load_problem(o.problem_path, domain);
  if (const auto* e = std::get_if<ParseError>(&p)) return fail(e->to_string());
  const auto& problem = std::get<pddl::Problem>(p);
  if (!o.goal_text.empty() && o.goal_text.find('(') != 0) return learn_paper_goal(o, domain, problem);
  std::vector<pddl::Literal> goal = problem.goal;
  if (!o.goal_text.empty()) {
    auto g = pddl::parse_goal_literals(o.goal_text, "--goal", domain, problem);
    if (const auto* e = std::get_if<ParseError>(&g)) return fail(e->to_string());
    goal = std::get<std::vector<pddl::Literal>>(g);
  }
  if (strips::Task::ground_atom_count(domain, problem) > strips::kMaxAtoms)
    return fail(o.problem_path + ": more than " + std::to_string(strips::kMaxAtoms) +
                " ground atoms; the learner's states hold at most that many");
  const strips::Task task(domain.without_preconditions(), problem);
  ExperimentWorld world;
  if (auto err = world.open(o, domain, problem, task)) return fail(*err);
  StripsLearnResult r;
  try {
    StripsLearner learner(task, world.executor(), &std::cout, o.strips);
    r = learner.learn(task.ground_all(goal));
  } catch (const std::runtime_error& e) {  // the link gave up, or the journal is another run's
    std::cout << std::flush;
    return fail(e.what());
  }
  print_findings(r);
  std::cout << world.link_summary();
  if (!o.save_domain_path.empty()) {
    std::ofstream out(o.save_domain_path);
    if (!out) return fail("cannot write domain file '" + o.save_domain_path + "'");
    out << "; learned by planning_host learn from " << o.domain_path << " and " << o.problem_path << "\n"
        << pddl::to_pddl(r.learned, r.comments());
  }
  if (!r.consistent) return 1;
  switch (r.status) {
    case GoalStatus::Reached: return 0;
    case GoalStatus::NoPlan: return 3;
    case GoalStatus::Budget: return 4;
    case GoalStatus::DeadEnd:
    case GoalStatus::SearchLimit: return 5;
  }
  return 1;
}

}  // namespace

int learn_main(int argc, char** argv) {
  LearnCliOptions o;
  CLI::App app{"", "planning_host learn"};
  add_learn_options(app, o);
  if (const auto status = cli::parse(app, argc, argv, kBadUsage)) return *status;
  if (!o.link_iface.empty() && o.domain_path.empty()) return fail("--link needs --domain and --problem");
  if (!o.journal_path.empty() && o.link_iface.empty()) return fail("--journal needs --link");
  if (!o.domain_path.empty()) return learn_pddl(o);
  if (!o.problem_path.empty() || !o.save_domain_path.empty()) return fail("--problem and --save-domain need --domain");
  if (o.goal_text.empty()) return fail("--goal is required (or --domain and --problem)");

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

  return finish_paper_run(o, recording, result);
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
