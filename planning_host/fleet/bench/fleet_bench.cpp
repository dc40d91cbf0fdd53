// fleet_bench: every fleet planner on the same generated instances in one run, beside each
// robot planned alone (the lower bound of any plan's sum of arrival ticks):
//   prio   prioritised planning (baseline, not complete)
//   cbs    conflict-based search within --cbs-nodes (baseline, optimal when it ends)
//   lacam  the complete configuration search's first plan (config_search.hpp)
//   fleet  plan_fleet: 2 rounds of prio, else lacam; then anytime repair (lns_repair.hpp)
//          for --repair-ms
// Instance families (MAPF's "random" scenarios on our route networks: seeded maps, seeded
// distinct starts and goals at decision points):
//   grid6  6x6 blocks, spacing 4, 10% of segments missing (issue 13's maps), 2..30 robots
//   grid8  8x8 blocks, spacing 4, 10% missing, 30..50 robots (the offline benchmark)
// Every plan is checked with first_conflict and illegal_motion (exit 1 on a bad plan).
// Times are the minimum over --reps repetitions (the machine is shared); "max" is the
// worst instance's time.
//
// usage: fleet_bench [--out FILE] [--seeds N] [--family grid6|grid8|all] [--cbs-nodes N]
//                    [--max-configs N] [--repair-ms MS] [--reps N]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "planning_host/fleet/config_search.hpp"
#include "planning_host/fleet/fleet_planner.hpp"
#include "route/map_generator.hpp"
#include "util/cli.hpp"

namespace {

using namespace rig::planning::fleet;
using rig::planning::RouteModel;

struct Options {
  std::string out_path = "planning_host/fleet/bench/RESULTS.txt";
  std::string family = "all";
  int seeds = 5;
  int cbs_nodes = 2000;
  int max_configs = 300000;
  double repair_ms = 500;
  int reps = 3;
};

struct Family {
  const char* name;
  rig::route::GridMapSpec map;  // its seed is replaced by the instance's
  std::vector<int> robots;
};

const Family kFamilies[] = {
    {"grid6", {6, 4, 0.1, 0}, {2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 20, 25, 30}},
    {"grid8", {8, 4, 0.1, 0}, {30, 40, 50}},
};

enum Method { kAlone, kPrio, kCbs, kLacam, kFleet, kMethods };
const char* const kNames[kMethods] = {"alone", "prio", "cbs", "lacam", "fleet"};

struct Totals {  // over the seeds of one robot count
  int solved = 0;
  double ms = 0;         // summed minimum times [ms]
  double max_ms = 0;     // the worst instance [ms]
  double soc = 0;        // summed sums of costs over the instances this method solved [tick]
  double alone_soc = 0;  // each-alone's sums of costs over the same instances [tick]
};

FleetResult run_method(Method m, SpaceTimeSearch& s, const std::vector<RobotTask>& t, const FleetOptions& fo) {
  switch (m) {
    case kAlone: return plan_each_alone(s, t, fo);
    case kPrio: return plan_prioritised(s, t, fo);
    case kCbs: return plan_cbs(s, t, fo);
    case kLacam: return plan_configurations(s, t, fo);
    default: return plan_fleet(s, t, fo);
  }
}

// Runs one method --reps times: the result of the last run and the minimum time [ms].
FleetResult timed(Method m, const RouteModel& model, const std::vector<RobotTask>& tasks, const FleetOptions& fo,
                  int reps, double& ms) {
  FleetResult result;
  ms = 1e300;
  for (int i = 0; i < reps; ++i) {
    SpaceTimeSearch search(model);  // a fresh heuristic cache each time: planning from cold
    const auto t0 = std::chrono::steady_clock::now();
    result = run_method(m, search, tasks, fo);
    ms = std::min(ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  return result;
}

// Plans one instance with every method into t; false on a bad plan.
bool one_instance(const Family& f, int n, int seed, const Options& o, const FleetOptions& fo, Totals (&t)[kMethods]) {
  rig::route::GridMapSpec spec = f.map;
  spec.seed = static_cast<std::uint64_t>(seed);
  const RouteModel model(rig::route::generate_grid_map(spec));
  const auto tasks = draw_tasks(model, n, static_cast<std::uint64_t>(seed * 1000 + n));
  FleetResult r[kMethods];
  for (int k = 0; k < kMethods; ++k) {
    double ms = 0;
    r[k] = timed(static_cast<Method>(k), model, tasks, fo, o.reps, ms);
    t[k].ms += ms;
    t[k].max_ms = std::max(t[k].max_ms, ms);
    if (!r[k].plan) continue;
    ++t[k].solved;
    if (k != kAlone && (first_conflict(*r[k].plan) || illegal_motion(model, *r[k].plan))) {
      std::cerr << "fleet_bench: a bad " << kNames[k] << " plan for " << n << " robots, " << f.name << " seed " << seed << "\n";
      return false;
    }
  }
  for (int k = kPrio; k < kMethods; ++k)
    if (r[k].plan && r[kAlone].plan) {
      t[k].soc += r[k].plan->sum_of_costs();
      t[k].alone_soc += r[kAlone].plan->sum_of_costs();
    }
  return true;
}

std::string header(const Options& o) {
  std::ostringstream out;
  out << "fleet_bench: " << o.seeds << " seeded instances per family and robot count, CBS limit " << o.cbs_nodes
      << " nodes, lacam limit " << o.max_configs << " configurations,\nfleet = prio (2 rounds) or else lacam, then "
      << o.repair_ms << " ms of repair; times = minimum of " << o.reps << "\n"
      << "solved: instances with a conflict-free plan; ms: mean (max) planning time per instance;\n"
      << "ratio: sum of arrival ticks over the instances the method solved / each robot alone on them (lower bound)\n\n"
      << "family robots | solved prio/cbs/lacam/fleet | ms prio | ms cbs | ms lacam (max) | ms fleet (max) "
         "| ratio prio | ratio cbs | ratio lacam | ratio fleet\n"
      << "-------------|-----------------------------|---------|--------|----------------|----------------"
         "|------------|-----------|-------------|------------\n";
  return out.str();
}

std::string row(const Family& f, int n, const Options& o, const Totals (&t)[kMethods]) {
  auto ratio = [](const Totals& x) { return x.alone_soc > 0 ? x.soc / x.alone_soc : 0.0; };
  char line[320];
  std::snprintf(line, sizeof line,
                "%-6s %6d | %4d/%4d/%4d/%4d / %-4d | %7.2f | %6.1f | %6.2f (%6.1f) | %6.1f (%6.1f) | %10.3f | %9.3f | %11.3f | %10.3f\n",
                f.name, n, t[kPrio].solved, t[kCbs].solved, t[kLacam].solved, t[kFleet].solved, o.seeds,
                t[kPrio].ms / o.seeds, t[kCbs].ms / o.seeds, t[kLacam].ms / o.seeds, t[kLacam].max_ms,
                t[kFleet].ms / o.seeds, t[kFleet].max_ms, ratio(t[kPrio]), ratio(t[kCbs]), ratio(t[kLacam]),
                ratio(t[kFleet]));
  return line;
}

int run(const Options& o) {
  std::string out = header(o);
  std::cout << out;
  FleetOptions fo;
  fo.max_cbs_nodes = static_cast<std::uint64_t>(o.cbs_nodes);
  fo.max_configs = static_cast<std::uint64_t>(o.max_configs);
  fo.repair_rounds = 1 << 30;
  fo.repair_time_ms = o.repair_ms;
  for (const Family& f : kFamilies) {
    if (o.family != "all" && o.family != f.name) continue;
    for (int n : f.robots) {
      Totals t[kMethods];
      for (int seed = 1; seed <= o.seeds; ++seed)
        if (!one_instance(f, n, seed, o, fo, t)) return 1;
      const std::string line = row(f, n, o, t);
      out += line;
      std::cout << line << std::flush;
    }
  }
  std::ofstream file(o.out_path);
  file << out;
  if (!file) {
    std::cerr << "fleet_bench: cannot write " << o.out_path << "\n";
    return 1;
  }
  std::cout << "fleet_bench: wrote " << o.out_path << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"", "fleet_bench"};
  rig::cli::configure(app,
                      "usage: fleet_bench [--out FILE] [--seeds N] [--family grid6|grid8|all] [--cbs-nodes N]\n"
                      "                   [--max-configs N] [--repair-ms MS] [--reps N]\n"
                      "Prioritised planning, CBS, the complete configuration search and the fleet planner (it with\n"
                      "anytime repair) on seeded generated instances, beside each robot alone (the lower bound).\n",
                      "");
  const auto positive = [](const std::string& placeholder) {
    return rig::cli::number_form<int>(placeholder, "a positive integer", [](int n) { return n >= 1; });
  };
  app.add_option("--out", o.out_path, "results file (default planning_host/fleet/bench/RESULTS.txt)")->type_name("FILE");
  app.add_option("--family", o.family, "grid6, grid8 or all (default all)")
      ->check(CLI::IsMember({"grid6", "grid8", "all"}))
      ->type_name("NAME");
  rig::cli::add_converted(app, "--seeds", o.seeds, positive("N"), "instances per family and robot count (default 5)");
  rig::cli::add_converted(app, "--cbs-nodes", o.cbs_nodes, positive("N"), "CBS gives up after N nodes (default 2000)");
  rig::cli::add_converted(app, "--max-configs", o.max_configs, positive("N"),
                          "the configuration search gives up after N configurations (default 300000)");
  rig::cli::add_converted(app, "--reps", o.reps, positive("N"), "repetitions; each time is the minimum (default 3)");
  int repair_ms = 500;
  rig::cli::add_converted(app, "--repair-ms", repair_ms, positive("MS"), "anytime repair's budget [ms] (default 500)");
  if (const auto status = rig::cli::parse(app, argc, argv, 1)) return *status;
  o.repair_ms = repair_ms;
  return run(o);
}
