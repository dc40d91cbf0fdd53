// fleet_bench: planning time and sum of arrival ticks for 2..15 robots on generated maps,
// prioritised planning against conflict-based search (CBS, optimal), beside each robot
// planned alone (the lower bound of any plan's sum of costs), all in the same run on the
// same maps and tasks. Every plan is checked with first_conflict and illegal_motion (exit
// 1 on a bad plan). Times are the minimum over --reps repetitions (the machine is shared).
//
// usage: fleet_bench [--out FILE] [--max-robots N] [--seeds N] [--blocks N] [--spacing N]
//                    [--cbs-nodes N] [--reps N]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "planning_host/fleet/fleet_planner.hpp"
#include "route/map_generator.hpp"
#include "util/cli.hpp"

namespace {

using namespace rig::planning::fleet;
using rig::planning::RouteModel;

struct Options {
  std::string out_path = "planning_host/fleet/bench/RESULTS.txt";
  int max_robots = 15;
  int seeds = 5;
  int blocks = 6;
  int spacing = 4;
  int cbs_nodes = 2000;
  int reps = 3;
};

struct Totals {  // over the seeds of one robot count
  int solved = 0;
  double ms = 0;      // summed minimum times [ms]
  double soc = 0;        // summed sums of costs over the instances this method solved [tick]
  double alone_soc = 0;  // each-alone's sums of costs over the same instances [tick]
  double nodes = 0;   // summed high-level nodes
};

using Planner = FleetResult (*)(SpaceTimeSearch&, const std::vector<RobotTask>&, const FleetOptions&);

// Runs one method --reps times: the result of the last run and the minimum time [ms].
FleetResult timed(Planner p, const RouteModel& model, const std::vector<RobotTask>& tasks, const FleetOptions& fo,
                  int reps, double& ms) {
  FleetResult result;
  ms = 1e300;
  for (int i = 0; i < reps; ++i) {
    SpaceTimeSearch search(model);  // a fresh heuristic cache each time: planning from cold
    const auto t0 = std::chrono::steady_clock::now();
    result = p(search, tasks, fo);
    ms = std::min(ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  return result;
}

int run(const Options& o) {
  std::ostringstream out;
  out << "fleet_bench: " << o.seeds << " generated maps per robot count (" << o.blocks << "x" << o.blocks
      << " blocks, spacing " << o.spacing << ", 10% segments missing), CBS limit " << o.cbs_nodes
      << " nodes, times = minimum of " << o.reps << "\n"
      << "SoC: sum of arrival ticks over the instances the method solved, and its ratio to each robot alone\n"
      << "on the same instances (the lower bound); ms: mean planning time per instance\n\n"
      << "robots | solved prio/cbs | ms prio | ms cbs | ms alone | SoC prio (ratio) | SoC cbs (ratio) | cbs nodes\n"
      << "-------|-----------------|---------|--------|----------|------------------|-----------------|----------\n";
  const Planner planners[3] = {plan_each_alone, plan_prioritised, plan_cbs};
  FleetOptions fo;
  fo.max_cbs_nodes = static_cast<std::uint64_t>(o.cbs_nodes);
  for (int n = 2; n <= o.max_robots; ++n) {
    Totals t[3];
    for (int seed = 1; seed <= o.seeds; ++seed) {
      const RouteModel model(rig::route::generate_grid_map({o.blocks, o.spacing, 0.1, static_cast<std::uint64_t>(seed)}));
      const auto tasks = draw_tasks(model, n, static_cast<std::uint64_t>(seed * 1000 + n));
      FleetResult r[3];
      double ms[3];
      for (int k = 0; k < 3; ++k) {
        r[k] = timed(planners[k], model, tasks, fo, o.reps, ms[k]);
        t[k].ms += ms[k];
        t[k].nodes += static_cast<double>(r[k].high_level_nodes);
        if (!r[k].plan) continue;
        ++t[k].solved;
        if (k > 0 && (first_conflict(*r[k].plan) || illegal_motion(model, *r[k].plan))) {
          std::cerr << "fleet_bench: a bad plan for " << n << " robots, seed " << seed << "\n";
          return 1;
        }
      }
      for (int k = 1; k < 3; ++k)
        if (r[k].plan && r[0].plan) {
          t[k].soc += r[k].plan->sum_of_costs();
          t[k].alone_soc += r[0].plan->sum_of_costs();
        }
    }
    char line[256];
    auto ratio = [](const Totals& x) { return x.alone_soc > 0 ? x.soc / x.alone_soc : 0.0; };
    std::snprintf(line, sizeof line, "%6d | %7d/%-7d | %7.2f | %6.2f | %8.2f | %8.0f (%5.3f) | %7.0f (%5.3f) | %8.0f\n", n,
                  t[1].solved, t[2].solved, t[1].ms / o.seeds, t[2].ms / o.seeds, t[0].ms / o.seeds, t[1].soc, ratio(t[1]),
                  t[2].soc, ratio(t[2]), t[2].nodes / o.seeds);
    out << line;
    std::cout << line << std::flush;
  }
  std::ofstream file(o.out_path);
  file << out.str();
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
                      "usage: fleet_bench [--out FILE] [--max-robots N] [--seeds N] [--blocks N] [--spacing N]\n"
                      "                   [--cbs-nodes N] [--reps N]\n"
                      "Prioritised planning against conflict-based search for 2..N robots on generated maps, beside\n"
                      "each robot planned alone (the lower bound), in the same run.\n",
                      "");
  const auto positive = [](const std::string& placeholder) {
    return rig::cli::number_form<int>(placeholder, "a positive integer", [](int n) { return n >= 1; });
  };
  app.add_option("--out", o.out_path, "results file (default planning_host/fleet/bench/RESULTS.txt)")->type_name("FILE");
  rig::cli::add_converted(app, "--max-robots", o.max_robots, positive("N"), "robots, 2..N (default 15)");
  rig::cli::add_converted(app, "--seeds", o.seeds, positive("N"), "maps per robot count (default 5)");
  rig::cli::add_converted(app, "--blocks", o.blocks, positive("N"), "city blocks per side (default 6)");
  rig::cli::add_converted(app, "--spacing", o.spacing, positive("N"), "cells between lines (default 4)");
  rig::cli::add_converted(app, "--cbs-nodes", o.cbs_nodes, positive("N"), "CBS gives up after N nodes (default 2000)");
  rig::cli::add_converted(app, "--reps", o.reps, positive("N"), "repetitions; each time is the minimum (default 3)");
  if (const auto status = rig::cli::parse(app, argc, argv, 1)) return *status;
  return run(o);
}
