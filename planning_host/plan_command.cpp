#include "planning_host/plan_command.hpp"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>

#include "planning_host/planner.hpp"
#include "planning_host/planner_cli.hpp"
#include "planning_host/sim_executor.hpp"
#include "route/route_cli.hpp"
#include "util/exit_status.hpp"

namespace rig::planning {

namespace {

const char* const kPlanDescription =
    "usage: planning_host plan --map FILE --from X,Y,D --to X,Y,D [options]\n"
    "\n"
    "Plans a route with the PSS planner and executes it on a simulated robot whose world\n"
    "has the --block cells impassable (unknown to the planner until the robot runs into\n"
    "them); prints a readable trace.\n";
const std::string kPlanFooter = exit_status_footer(
    {{ExitStatus::Ok, "goal reached"}, {ExitStatus::Unreachable, "goal unreachable"}, {ExitStatus::BadInput, "bad input"}});

struct Interrupt {
  std::size_t after_executed = 0;
  RouteOperatorEntry entry;
};

struct Options {
  std::string map_path, trace_json, history_path;
  std::optional<route::State> from, to;
  std::vector<route::Cell> blocks;
  PlannerConfig config;
  std::size_t window = 2;
  double noise_m = 0.0;
  std::uint64_t seed = 1;
  bool quiet = false;
  std::vector<Interrupt> interrupts;
};

constexpr int kBadInput = code(ExitStatus::BadInput);

int bad(const std::string& what) {
  std::cerr << "planning_host plan: " << what << "\n";
  return kBadInput;
}

template <class T>
bool parse_number(const std::string& t, T& out) {
  auto [p, e] = std::from_chars(t.data(), t.data() + t.size(), out);
  return !t.empty() && e == std::errc() && p == t.data() + t.size();
}

// "N:criterion=NAME" etc. (see --interrupt in --help); nullopt with `why` set on error.
std::optional<Interrupt> parse_interrupt(const std::string& v, std::string& why) {
  const auto colon = v.find(':');
  const auto eq = v.find('=');
  Interrupt in;
  if (colon == std::string::npos || eq == std::string::npos || eq < colon ||
      !parse_number(v.substr(0, colon), in.after_executed)) {
    why = "expected N:ENTRY, e.g. 2:remove-rule=turn-left";
    return std::nullopt;
  }
  const std::string key = v.substr(colon + 1, eq - colon - 1), val = v.substr(eq + 1);
  if (key == "criterion") {
    auto c = criterion_by_name(val);
    if (!c) { why = "unknown criterion '" + val + "'"; return std::nullopt; }
    in.entry = {RouteOperatorEntry::SetCriterion{*c}};
  } else if (key == "remove-rule") {
    in.entry = {RouteOperatorEntry::RemoveRule{val}};
  } else if (key == "add-rule") {
    auto r = standard_rule(val);
    if (!r) { why = "unknown rule '" + val + "'"; return std::nullopt; }
    in.entry = {RouteOperatorEntry::AddRule{*r}};
  } else if (key == "block" || key == "clear") {
    auto c = route::parse_cell(val);
    if (!c) { why = "expected X,Y after " + key + "="; return std::nullopt; }
    in.entry = {RouteOperatorEntry::Instruct{CellInstruction{*c, key == "block"}}};
  } else {
    why = "unknown entry '" + key + "'";
    return std::nullopt;
  }
  return in;
}

cli::ValueForm<Interrupt> interrupt_form() {
  return {"N:ENTRY", "N:ENTRY", [](const std::string& text) {
            std::string why;
            auto in = parse_interrupt(text, why);
            if (!in) throw CLI::ValidationError("--interrupt '" + text + "': " + why);
            return in;
          }};
}

// The options of `plan` on `app`, written into `o`.
void add_plan_options(CLI::App& app, Options& o) {
  cli::configure(app, kPlanDescription, kPlanFooter);
  app.add_option("--map", o.map_path, "route map (maps/*.map format)")->type_name("FILE")->required();
  cli::add_converted(app, "--from", o.from, route::state_form(), "the robot's present state, e.g. 3,3,S")->required();
  cli::add_converted(app, "--to", o.to, route::state_form(), "the goal state (a decision point), e.g. 15,9,E")->required();
  cli::add_repeated(app, "--block", o.blocks, route::cell_form(), "an obstacle in the simulated world (repeatable)");
  cli::add_converted(app, "--mode", o.config.mode, plan_mode_form(),
                     "plan the whole route before executing (default), or hand out\n"
                     "actions as soon as a prefix exists");
  cli::add_converted(app, "--window", o.window,
                     cli::number_form<std::size_t>("N", "a positive integer", [](std::size_t n) { return n > 0; }),
                     "actions the simulated executor queues (stream mode; default 2)");
  app.add_option("--trace-json", o.trace_json, "write the trace events as a JSON array (see planning_host/TRACE.md)")
      ->type_name("FILE");
  app.add_option("--history", o.history_path, "history map: loaded before planning (missing = empty), saved after")
      ->type_name("FILE");
  cli::add_converted(app, "--criterion", o.config.criterion, criterion_form(),
                     "evaluation criterion: manhattan (default), euclidean, fewest-turns");
  app.add_flag_callback("--no-global", [&o] { o.config.global_mode = false; },
                        "PFS local mode only: the goal is the subgoal");
  cli::add_converted(app, "--odometry-noise", o.noise_m,
                     cli::number_form<double>("M", "metres >= 0", [](double m) { return m >= 0; }),
                     "uniform odometry error of the simulated robot [m] (default 0)");
  cli::add_converted(app, "--seed", o.seed, cli::number_form<std::uint64_t>("N", "an unsigned integer"),
                     "seed for the odometry noise (default 1)");
  cli::add_repeated(app, "--interrupt", o.interrupts, interrupt_form(),
                    "operator input entering DEQ_P with an interrupt once N actions\n"
                    "have been executed (repeatable). ENTRY: criterion=NAME,\n"
                    "remove-rule=NAME, add-rule=NAME (one of go-ahead, turn-left,\n"
                    "turn-right, turn-around), block=X,Y or clear=X,Y (an\n"
                    "instruction for an abnormal state)");
  app.add_flag("--quiet", o.quiet, "print only the outcome line");
}

}  // namespace

int run_plan_command(const std::vector<std::string>& args) {
  Options o;
  CLI::App app{"", "planning_host plan"};
  add_plan_options(app, o);
  if (const auto status = cli::parse(app, args, kBadInput)) return *status;

  auto loaded = route::RouteMap::load(o.map_path);
  if (auto* e = std::get_if<route::MapError>(&loaded)) return bad(e->to_string());
  const route::RouteMap map = std::get<route::RouteMap>(std::move(loaded));
  for (const auto& c : o.blocks)
    if (!map.in_bounds(c)) return bad("--block " + std::to_string(c.x) + "," + std::to_string(c.y) + " lies outside the map");
  HistoryMap history;
  if (!o.history_path.empty()) {
    auto h = HistoryMap::load(o.history_path);
    if (auto* e = std::get_if<route::MapError>(&h)) return bad(e->to_string());
    history = std::get<HistoryMap>(std::move(h));
  }

  Planner planner(map, history, o.config);
  if (auto err = planner.start(*o.from, *o.to)) return bad(*err);
  SimExecutor world(map, o.blocks, *o.from, o.noise_m, o.seed);
  const std::size_t window = o.config.mode == PlanMode::Full ? std::numeric_limits<std::size_t>::max() : o.window;
  std::size_t printed = 0;
  std::size_t next_interrupt = 0;
  std::stable_sort(o.interrupts.begin(), o.interrupts.end(),
                   [](const Interrupt& a, const Interrupt& b) { return a.after_executed < b.after_executed; });
  const SimRun run = drive(planner, world, window, [&](std::size_t executed) {
    for (; next_interrupt < o.interrupts.size() && o.interrupts[next_interrupt].after_executed <= executed; ++next_interrupt)
      planner.interrupt(o.interrupts[next_interrupt].entry);
    for (; printed < planner.trace().size(); ++printed)
      if (!o.quiet) std::cout << to_text(planner.trace()[printed]) << "\n";
  });
  if (!run.error.empty()) return bad("internal: " + run.error);

  if (!o.trace_json.empty()) {
    std::ofstream out(o.trace_json, std::ios::binary | std::ios::trunc);
    if (!out || !(out << to_json(planner.trace())).flush()) return bad("cannot write --trace-json " + o.trace_json);
  }
  if (!o.history_path.empty())
    if (auto err = planner.history().save(o.history_path)) return bad(*err);

  if (planner.status() == PlannerStatus::AtGoal) {
    std::cout << "goal reached: " << route::to_string(world.robot()) << " after " << run.executed.size() << " actions, "
              << world.cells_travelled() << " cells travelled, " << planner.history().entries().size()
              << " finding(s) in the history map\n";
    return code(ExitStatus::Ok);
  }
  std::cout << "goal unreachable: " << planner.unreachable_reason() << "\n";
  return code(ExitStatus::Unreachable);
}

}  // namespace rig::planning
