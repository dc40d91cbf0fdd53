#include "planning_host/plan_command.hpp"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>

#include "planning_host/planner.hpp"
#include "planning_host/sim_executor.hpp"

namespace rig::planning {

const char* const kPlanUsage =
    "usage: planning_host plan --map FILE --from X,Y,D --to X,Y,D [options]\n"
    "\n"
    "Plans a route with the PSS planner and executes it on a simulated robot whose world\n"
    "has the --block cells impassable (unknown to the planner until the robot runs into\n"
    "them); prints a readable trace.\n"
    "\n"
    "  --map FILE          route map (maps/*.map format)\n"
    "  --from X,Y,D        the robot's present state, e.g. 3,3,S\n"
    "  --to X,Y,D          the goal state (a decision point), e.g. 15,9,E\n"
    "  --block X,Y         an obstacle in the simulated world (repeatable)\n"
    "  --mode full|stream  plan the whole route before executing (default), or hand out\n"
    "                      actions as soon as a prefix exists\n"
    "  --window N          actions the simulated executor queues (stream mode; default 2)\n"
    "  --trace-json FILE   write the trace events as a JSON array (see planning_host/TRACE.md)\n"
    "  --history FILE      history map: loaded before planning (missing = empty), saved after\n"
    "  --criterion NAME    evaluation criterion: manhattan (default), euclidean, fewest-turns\n"
    "  --no-global         PFS local mode only: the goal is the subgoal\n"
    "  --odometry-noise M  uniform odometry error of the simulated robot [m] (default 0)\n"
    "  --seed N            seed for the odometry noise (default 1)\n"
    "  --interrupt N:ENTRY operator input entering DEQ_P with an interrupt once N actions\n"
    "                      have been executed (repeatable). ENTRY: criterion=NAME,\n"
    "                      remove-rule=NAME, add-rule=NAME (one of go-ahead, turn-left,\n"
    "                      turn-right, turn-around), block=X,Y or clear=X,Y (an\n"
    "                      instruction for an abnormal state)\n"
    "  --quiet             print only the outcome line\n"
    "\n"
    "Exit status: 0 goal reached, 2 goal unreachable, 1 bad input.\n";

namespace {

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

int bad(const std::string& what) {
  std::cerr << "planning_host plan: " << what << "\n";
  return 1;
}

std::optional<route::Cell> parse_cell(const std::string& t) {
  const auto c = t.find(',');
  if (c == std::string::npos) return std::nullopt;
  route::Cell cell;
  const char* b = t.data();
  auto [p1, e1] = std::from_chars(b, b + c, cell.x);
  auto [p2, e2] = std::from_chars(b + c + 1, b + t.size(), cell.y);
  if (e1 != std::errc() || e2 != std::errc() || p1 != b + c || p2 != b + t.size() || cell.x < 0 || cell.y < 0)
    return std::nullopt;
  return cell;
}

template <class T>
bool parse_number(const std::string& t, T& out);

// "N:criterion=NAME" etc. (see kPlanUsage); nullopt with `why` set on error.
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
    auto c = parse_cell(val);
    if (!c) { why = "expected X,Y after " + key + "="; return std::nullopt; }
    in.entry = {RouteOperatorEntry::Instruct{CellInstruction{*c, key == "block"}}};
  } else {
    why = "unknown entry '" + key + "'";
    return std::nullopt;
  }
  return in;
}

template <class T>
bool parse_number(const std::string& t, T& out) {
  auto [p, e] = std::from_chars(t.data(), t.data() + t.size(), out);
  return !t.empty() && e == std::errc() && p == t.data() + t.size();
}

}  // namespace

int run_plan_command(const std::vector<std::string>& args) {
  Options o;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::cout << kPlanUsage;
      return 0;
    }
    if (a == "--no-global") { o.config.global_mode = false; continue; }
    if (a == "--quiet") { o.quiet = true; continue; }
    if (i + 1 >= args.size()) return bad(a.rfind("--", 0) == 0 ? a + " needs a value" : "unexpected argument '" + a + "' (see --help)");
    const std::string& v = args[++i];
    if (a == "--map") o.map_path = v;
    else if (a == "--trace-json") o.trace_json = v;
    else if (a == "--history") o.history_path = v;
    else if (a == "--from" || a == "--to") {
      auto s = route::parse_state(v);
      if (!s) return bad(a + " '" + v + "': expected X,Y,D with D one of N,E,S,W");
      (a == "--from" ? o.from : o.to) = s;
    } else if (a == "--block") {
      auto c = parse_cell(v);
      if (!c) return bad("--block '" + v + "': expected X,Y");
      o.blocks.push_back(*c);
    } else if (a == "--mode") {
      if (v == "full") o.config.mode = PlanMode::Full;
      else if (v == "stream") o.config.mode = PlanMode::Stream;
      else return bad("--mode '" + v + "': expected full or stream");
    } else if (a == "--window") {
      if (!parse_number(v, o.window) || o.window == 0) return bad("--window '" + v + "': expected a positive integer");
    } else if (a == "--criterion") {
      if (!criterion_by_name(v)) return bad("--criterion '" + v + "': expected manhattan, euclidean or fewest-turns");
      o.config.criterion = v;
    } else if (a == "--odometry-noise") {
      char* end = nullptr;
      o.noise_m = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || o.noise_m < 0) return bad("--odometry-noise '" + v + "': expected metres >= 0");
    } else if (a == "--interrupt") {
      std::string why;
      auto in = parse_interrupt(v, why);
      if (!in) return bad("--interrupt '" + v + "': " + why);
      o.interrupts.push_back(std::move(*in));
    } else if (a == "--seed") {
      if (!parse_number(v, o.seed)) return bad("--seed '" + v + "': expected an unsigned integer");
    } else {
      return bad("unknown option '" + a + "' (see --help)");
    }
  }
  if (o.map_path.empty()) return bad("--map is required (see --help)");
  if (!o.from) return bad("--from is required (see --help)");
  if (!o.to) return bad("--to is required (see --help)");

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
    return 0;
  }
  std::cout << "goal unreachable: " << planner.unreachable_reason() << "\n";
  return 2;
}

}  // namespace rig::planning
