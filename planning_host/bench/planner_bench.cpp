// planner_bench: incremental re-planning (D* Lite, the PFS global mode) against A* from
// scratch on the same graph, on generated maps with blockages discovered one at a time
// along the route (PAPER.md §3.1 scaled up; issue §7). Both run in the same process on
// the same sequence of maps, starts and blockages; node expansions and wall time per
// re-plan are printed and written to a file.
//
// Each scenario runs --reps times and every search's time is the minimum over the
// repetitions (the machine is shared); expansions are deterministic.
//
// usage: planner_bench [--out FILE] [--blockages N] [--seeds N] [--reps N]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "planning_host/pfs_global.hpp"
#include "route/map_generator.hpp"
#include "util/cli.hpp"

namespace {

using rig::planning::AStar;
using rig::planning::DStarLite;
using rig::planning::RouteModel;
using rig::planning::SearchResult;
using rig::route::Cell;
using rig::route::Dir;
using rig::route::State;

struct Round {
  double inc_ms = 0, scratch_ms = 0;
  std::uint64_t inc_exp = 0, scratch_exp = 0;
  int route_cells = -1;
};

struct Totals {
  double initial_ms = 0, replan_ms = 0;
  std::uint64_t initial_exp = 0, replan_exp = 0;
  int replans = 0;
};

template <class F>
double time_ms(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

State nearest_dp(const RouteModel& m, Cell c, Dir d) {
  for (int r = 0; r < m.width(); ++r)
    for (int y = c.y - r; y <= c.y + r; ++y)
      for (int x = c.x - r; x <= c.x + r; ++x)
        if (m.lines().is_decision_point({x, y})) return {x, y, d};
  return {c.x, c.y, d};
}

// One scenario: route from near the top-left to near the bottom-right corner; after each
// search the robot drives 1/(remaining blockages + 1) of the route and finds the next
// cell blocked. The incremental and the from-scratch search see identical situations.
// Deterministic apart from the times.
std::vector<Round> scenario(int side_cells, std::uint64_t seed, int blockages) {
  const int spacing = 3;
  RouteModel model(rig::route::generate_grid_map({(side_cells - 1) / spacing, spacing, 0.1, seed}));
  const State goal = nearest_dp(model, {model.width() - 4, model.height() - 4}, Dir::E);
  State start = nearest_dp(model, {3, 3}, Dir::S);
  DStarLite dstar(model);
  AStar astar(model);
  dstar.reset(goal);
  std::vector<Round> rounds;
  for (int round = 0; round <= blockages; ++round) {
    SearchResult a, b;
    Round r;
    r.inc_ms = time_ms([&] { a = dstar.compute(start); });
    r.scratch_ms = time_ms([&] { b = astar.search(start, goal); });
    if (a.found != b.found || a.cost != b.cost) {
      std::cerr << "planner_bench: D* Lite and A* disagree (seed " << seed << ", round " << round << ")\n";
      std::exit(1);
    }
    r.inc_exp = a.expansions;
    r.scratch_exp = b.expansions;
    r.route_cells = a.found ? rig::planning::cells_of(a.cost) : -1;
    rounds.push_back(r);
    if (!a.found || round == blockages) break;
    const std::size_t n = a.path.size();
    std::size_t k = n / static_cast<std::size_t>(blockages - round + 1);
    if (k < 1) k = 1;
    if (k + 1 >= n) break;
    const Cell blocked = a.path[k].cell();
    std::size_t at = k - 1;
    while (at > 0 && a.path[at].cell() == blocked) --at;
    start = a.path[at];
    model.set_blocked(blocked, true);
    dstar.cell_changed(blocked);
  }
  return rounds;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out_path = "planner_bench.txt";
  int blockages = 20, seeds = 3, reps = 3;
  CLI::App app{"", "planner_bench"};
  rig::cli::configure(app,
                      "usage: planner_bench [--out FILE] [--blockages N] [--seeds N] [--reps N]\n"
                      "D* Lite re-planning against A* from scratch on 256x256 and 1024x1024 generated maps\n"
                      "with blockages discovered one at a time.\n",
                      "");
  const auto positive = [](const std::string& placeholder) {
    return rig::cli::number_form<int>(placeholder, "a positive integer", [](int n) { return n >= 1; });
  };
  app.add_option("--out", out_path, "results file (default planner_bench.txt)")->type_name("FILE");
  rig::cli::add_converted(app, "--blockages", blockages, positive("N"), "blockages per route (default 20)");
  rig::cli::add_converted(app, "--seeds", seeds, positive("N"), "generated maps per size (default 3)");
  rig::cli::add_converted(app, "--reps", reps, positive("N"), "repetitions; each time is the minimum (default 3)");
  if (const auto status = rig::cli::parse(app, argc, argv, 1)) return *status;
  std::string report = "planner_bench: PFS global mode, D* Lite (incremental) vs A* from scratch, same run\n";
  report += "maps: generated lattice, spacing 3 cells, 10% segments missing; " + std::to_string(blockages) +
            " blockages discovered one at a time along the route; " + std::to_string(seeds) +
            " seeds per size; times: minimum of " + std::to_string(reps) + " repetitions\n\n";
  std::string log;
  for (int side : {256, 1024}) {
    Totals inc, scratch;
    for (int seed = 1; seed <= seeds; ++seed) {
      std::vector<Round> best = scenario(side, static_cast<std::uint64_t>(seed), blockages);
      for (int rep = 1; rep < reps; ++rep) {
        const std::vector<Round> again = scenario(side, static_cast<std::uint64_t>(seed), blockages);
        for (std::size_t i = 0; i < best.size() && i < again.size(); ++i) {
          best[i].inc_ms = std::min(best[i].inc_ms, again[i].inc_ms);
          best[i].scratch_ms = std::min(best[i].scratch_ms, again[i].scratch_ms);
        }
      }
      for (std::size_t i = 0; i < best.size(); ++i) {
        const Round& r = best[i];
        Totals* both[2] = {&inc, &scratch};
        const double ms[2] = {r.inc_ms, r.scratch_ms};
        const std::uint64_t ex[2] = {r.inc_exp, r.scratch_exp};
        for (int k = 0; k < 2; ++k) {
          if (i == 0) {
            both[k]->initial_ms += ms[k];
            both[k]->initial_exp += ex[k];
          } else {
            both[k]->replan_ms += ms[k];
            both[k]->replan_exp += ex[k];
            both[k]->replans++;
          }
        }
        char line[200];
        std::snprintf(line, sizeof line,
                      "  %4d x %-4d seed %d round %2zu: route %5d cells | D* Lite %8llu exp %9.3f ms | A* %8llu exp %9.3f ms\n",
                      side, side, seed, i, r.route_cells, static_cast<unsigned long long>(r.inc_exp), r.inc_ms,
                      static_cast<unsigned long long>(r.scratch_exp), r.scratch_ms);
        log += line;
      }
    }
    char b[640];
    std::snprintf(b, sizeof b,
                  "%d x %d cells\n"
                  "  initial search     D* Lite %10.0f exp %9.2f ms   A* %10.0f exp %9.2f ms   (mean of %d)\n"
                  "  per re-plan        D* Lite %10.0f exp %9.3f ms   A* %10.0f exp %9.3f ms   (mean of %d)\n"
                  "  re-plan ratio      A*/D* Lite expansions %.1fx, time %.1fx\n\n",
                  side, side, double(inc.initial_exp) / seeds, inc.initial_ms / seeds, double(scratch.initial_exp) / seeds,
                  scratch.initial_ms / seeds, seeds, double(inc.replan_exp) / inc.replans, inc.replan_ms / inc.replans,
                  double(scratch.replan_exp) / scratch.replans, scratch.replan_ms / scratch.replans, inc.replans,
                  double(scratch.replan_exp) / double(inc.replan_exp), scratch.replan_ms / inc.replan_ms);
    report += b;
  }
  report += "per search:\n" + log;
  std::cout << report;
  std::ofstream out(out_path);
  if (!out || !(out << report).flush()) {
    std::cerr << "planner_bench: cannot write " << out_path << "\n";
    return 1;
  }
  std::cout << "written to " << out_path << "\n";
  return 0;
}
