// planner_bench: the PFS global mode's incremental re-planning on the decision-point
// graph (DecisionGraphSearch, what the planner uses) against searches from scratch — A*
// on the cell graph (the baseline), A* on the decision-point graph — and, on maps up to
// 1024 x 1024, the cell-level D* Lite it replaced. Generated maps, blockages discovered
// one at a time along the route (PAPER.md §3.1 scaled up; issue 17). Every search runs
// in the same process on the same sequence of maps, starts and blockages and must agree
// on the cost (exit 1 otherwise).
//
// Each scenario runs --reps times and every search's time is the minimum over the
// repetitions (the machine is shared); expansions are deterministic.
//
// usage: planner_bench [--out FILE] [--sizes N,N] [--seeds N] [--blockages N]
//                      [--large-seeds N] [--large-blockages N] [--repair-budget F] [--reps N]
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "planning_host/dp_search.hpp"
#include "planning_host/pfs_global.hpp"
#include "route/map_generator.hpp"
#include "util/cli.hpp"

namespace {

using rig::planning::AStar;
using rig::planning::DecisionGraphAStar;
using rig::planning::DecisionGraphSearch;
using rig::planning::DStarLite;
using rig::planning::RouteModel;
using rig::planning::SearchResult;
using rig::route::Cell;
using rig::route::Dir;
using rig::route::State;

enum Searcher : std::size_t { kNew, kCellAStar, kDpAStar, kCellDStar, kSearchers };
constexpr std::array<const char*, kSearchers> kNames{"DP D* Lite", "A* cells", "A* DP graph", "D* Lite cells"};
constexpr int kLargestCellDStarSide = 1024;  // beyond: 1 GB of cell-level D* Lite, skipped

struct Measure {
  double ms = 0;
  std::uint64_t expansions = 0;
  bool ran = false;
};

struct Round {
  std::array<Measure, kSearchers> m{};
  int route_cells = -1;
  bool started_over = false;
};

struct Memory {  // [bytes]
  std::size_t model = 0, graph = 0, search = 0, cell_astar = 0, dp_astar = 0, cell_dstar = 0;
  std::uint32_t decision_points = 0;
};

struct Scenario {
  std::vector<Round> rounds;
  Memory memory;
};

template <class F>
SearchResult timed(Measure& m, F&& search) {
  const auto t0 = std::chrono::steady_clock::now();
  SearchResult r = search();
  m.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  m.expansions = r.expansions;
  m.ran = true;
  return r;
}

State nearest_dp(const RouteModel& m, Cell c, Dir d) {
  for (int r = 0; r < m.width(); ++r)
    for (int y = c.y - r; y <= c.y + r; ++y)
      for (int x = c.x - r; x <= c.x + r; ++x)
        if (m.lines().is_decision_point({x, y})) return {x, y, d};
  return {c.x, c.y, d};
}

[[noreturn]] void disagree(const char* which, std::uint64_t seed, std::size_t round) {
  std::cerr << "planner_bench: " << which << " and DP D* Lite disagree (seed " << seed << ", round " << round << ")\n";
  std::exit(1);
}

// The searches of one scenario, on one model.
struct Searches {
  Searches(RouteModel& m, bool with_cell_dstar, double repair_budget)
      : model(m), inc(m, repair_budget), cell_astar(m), dp_astar(inc.graph()) {
    if (with_cell_dstar) cell_dstar.emplace(m);
  }
  RouteModel& model;
  DecisionGraphSearch inc;
  AStar cell_astar;
  DecisionGraphAStar dp_astar;
  std::optional<DStarLite> cell_dstar;

  void reset(State goal) {
    inc.reset(goal);
    if (cell_dstar) cell_dstar->reset(goal);
  }
  void block(Cell c) {
    model.set_blocked(c, true);
    inc.cell_changed(c);
    if (cell_dstar) cell_dstar->cell_changed(c);
  }
  // Every search from `start`; exits when one disagrees with the incremental search.
  SearchResult run(State start, State goal, Round& r, std::uint64_t seed, std::size_t round) {
    const SearchResult a = timed(r.m[kNew], [&] { return inc.compute(start); });
    r.started_over = inc.last_started_over();
    const auto check = [&](Searcher s, const SearchResult& b) {
      if (a.found != b.found || a.cost != b.cost) disagree(kNames[s], seed, round);
    };
    check(kCellAStar, timed(r.m[kCellAStar], [&] { return cell_astar.search(start, goal); }));
    check(kDpAStar, timed(r.m[kDpAStar], [&] { return dp_astar.search(start, goal); }));
    if (cell_dstar) check(kCellDStar, timed(r.m[kCellDStar], [&] { return cell_dstar->compute(start); }));
    r.route_cells = a.found ? rig::planning::cells_of(a.cost) : -1;
    return a;
  }
  Memory memory() const {
    return {model.width() * static_cast<std::size_t>(model.height()) * 2,  // lines + blocked flags
            inc.graph().memory_bytes(),
            inc.memory_bytes(),
            cell_astar.memory_bytes(),
            dp_astar.memory_bytes(),
            cell_dstar ? cell_dstar->memory_bytes() : 0,
            inc.graph().decision_points()};
  }
};

// One scenario: route from near the top-left to near the bottom-right corner; after each
// search the robot drives 1/(remaining blockages + 1) of the route and finds the next
// cell blocked. Deterministic apart from the times.
Scenario scenario(int side_cells, std::uint64_t seed, int blockages, double repair_budget) {
  const int spacing = 3;
  RouteModel model(rig::route::generate_grid_map({(side_cells - 1) / spacing, spacing, 0.1, seed}));
  const State goal = nearest_dp(model, {model.width() - 4, model.height() - 4}, Dir::E);
  State start = nearest_dp(model, {3, 3}, Dir::S);
  Searches s(model, side_cells <= kLargestCellDStarSide, repair_budget);
  s.reset(goal);
  Scenario out;
  for (int round = 0; round <= blockages; ++round) {
    Round r;
    const SearchResult a = s.run(start, goal, r, seed, out.rounds.size());
    out.rounds.push_back(r);
    if (!a.found || round == blockages) break;
    const std::size_t n = a.path.size();
    const std::size_t k = std::max<std::size_t>(1, n / static_cast<std::size_t>(blockages - round + 1));
    if (k + 1 >= n) break;
    const Cell blocked = a.path[k].cell();
    std::size_t at = k - 1;
    while (at > 0 && a.path[at].cell() == blocked) --at;
    start = a.path[at];
    s.block(blocked);
  }
  out.memory = s.memory();
  return out;
}

// The scenario --reps times, each search's time the minimum.
Scenario best_of(int side, std::uint64_t seed, int blockages, int reps, double repair_budget) {
  Scenario best = scenario(side, seed, blockages, repair_budget);
  for (int rep = 1; rep < reps; ++rep) {
    const Scenario again = scenario(side, seed, blockages, repair_budget);
    for (std::size_t i = 0; i < best.rounds.size() && i < again.rounds.size(); ++i)
      for (std::size_t k = 0; k < kSearchers; ++k)
        best.rounds[i].m[k].ms = std::min(best.rounds[i].m[k].ms, again.rounds[i].m[k].ms);
  }
  return best;
}

struct Sums {
  std::array<double, kSearchers> initial_ms{}, replan_ms{};
  std::array<double, kSearchers> initial_exp{}, replan_exp{};
  int initials = 0, replans = 0, started_over = 0;
  double ratio_sum = 0, ratio_min = 1e300;  // A* cells / DP D* Lite expansions, per re-plan
  double worst_time = 0, worst_time_dp = 0;  // DP D* Lite time / A* (cells, DP graph) time
  std::string worst_where;
  bool cell_dstar = false;
  Memory memory;
};

void add(Sums& t, const Round& r, std::uint64_t seed, std::size_t round) {
  const bool initial = round == 0;
  for (std::size_t k = 0; k < kSearchers; ++k) {
    (initial ? t.initial_ms : t.replan_ms)[k] += r.m[k].ms;
    (initial ? t.initial_exp : t.replan_exp)[k] += static_cast<double>(r.m[k].expansions);
  }
  t.cell_dstar = r.m[kCellDStar].ran;
  if (initial) {
    ++t.initials;
    return;
  }
  ++t.replans;
  t.started_over += r.started_over ? 1 : 0;
  const double ratio = static_cast<double>(r.m[kCellAStar].expansions) /
                       static_cast<double>(std::max<std::uint64_t>(1, r.m[kNew].expansions));
  t.ratio_sum += ratio;
  t.ratio_min = std::min(t.ratio_min, ratio);
  t.worst_time_dp = std::max(t.worst_time_dp, r.m[kNew].ms / r.m[kDpAStar].ms);
  if (const double tr = r.m[kNew].ms / r.m[kCellAStar].ms; tr > t.worst_time) {
    t.worst_time = tr;
    char b[160];
    std::snprintf(b, sizeof b, "seed %llu round %zu: %.3f ms vs %.3f ms", static_cast<unsigned long long>(seed), round,
                  r.m[kNew].ms, r.m[kCellAStar].ms);
    t.worst_where = b;
  }
}

std::string round_line(int side, std::uint64_t seed, std::size_t i, const Round& r) {
  char b[400];
  int n = std::snprintf(b, sizeof b, "  %4d x %-4d seed %llu round %2zu: route %5d cells", side, side,
                        static_cast<unsigned long long>(seed), i, r.route_cells);
  for (std::size_t k = 0; k < kSearchers; ++k)
    if (r.m[k].ran)
      n += std::snprintf(b + n, sizeof b - static_cast<std::size_t>(n), " | %s %9llu exp %9.3f ms%s", kNames[k],
                         static_cast<unsigned long long>(r.m[k].expansions), r.m[k].ms,
                         k == kNew && r.started_over && i > 0 ? " (started over)" : "");
  return std::string(b) + "\n";
}

std::string means_line(const char* what, const std::array<double, kSearchers>& exp,
                       const std::array<double, kSearchers>& ms, int n, bool cell_dstar) {
  std::string s = std::string("  ") + what;
  for (std::size_t k = 0; k < kSearchers; ++k) {
    if (k == kCellDStar && !cell_dstar) continue;
    char b[120];
    std::snprintf(b, sizeof b, " | %s %10.0f exp %9.3f ms", kNames[k], exp[k] / n, ms[k] / n);
    s += b;
  }
  return s + "   (mean of " + std::to_string(n) + ")\n";
}

double mib(std::size_t bytes) { return static_cast<double>(bytes) / (1024.0 * 1024.0); }

std::string summary(int side, const Sums& t) {
  std::string s = std::to_string(side) + " x " + std::to_string(side) + " cells\n";
  s += means_line("initial search", t.initial_exp, t.initial_ms, t.initials, t.cell_dstar);
  s += means_line("per re-plan   ", t.replan_exp, t.replan_ms, t.replans, t.cell_dstar);
  const Memory& m = t.memory;
  char cell_dstar[64] = "";
  if (t.cell_dstar) std::snprintf(cell_dstar, sizeof cell_dstar, "; D* Lite cells %.1f MiB", mib(m.cell_dstar));
  char b[1400];
  std::snprintf(
      b, sizeof b,
      "  expansions per re-plan, A* cells / DP D* Lite: %.1fx the mean of the per-re-plan ratios, %.1fx the ratio of "
      "the means, %.1fx the smallest\n"
      "  expansions per re-plan, A* DP graph / DP D* Lite: %.1fx the ratio of the means\n"
      "  time per re-plan, A* cells / DP D* Lite: %.1fx the ratio of the means\n"
      "  worst single re-plan, DP D* Lite time / A* cells time: %.3f (%s); / A* DP graph time: %.3f\n"
      "  re-plans that started over (repair over its budget): %d of %d\n"
      "  memory per map: model %.1f MiB; decision graph %.1f MiB (%u decision points); DP D* Lite %.1f MiB with the "
      "graph; A* cells %.1f MiB; A* DP graph %.1f MiB%s\n\n",
      t.ratio_sum / t.replans, t.replan_exp[kCellAStar] / t.replan_exp[kNew], t.ratio_min,
      t.replan_exp[kDpAStar] / t.replan_exp[kNew], t.replan_ms[kCellAStar] / t.replan_ms[kNew], t.worst_time,
      t.worst_where.c_str(), t.worst_time_dp, t.started_over, t.replans, mib(m.model), mib(m.graph), m.decision_points,
      mib(m.search), mib(m.cell_astar), mib(m.dp_astar), cell_dstar);
  return s + b;
}

struct Options {
  std::string out_path = "planning_host/bench/RESULTS.txt";
  std::vector<int> sizes{1024, 4096};
  int seeds = 3, blockages = 20, large_seeds = 2, large_blockages = 10, reps = 3;
  double repair_budget = DecisionGraphSearch::kRepairBudgetFraction;
  bool large(int side) const { return side > kLargestCellDStarSide; }
};

std::optional<int> parse_options(Options& o, int argc, char** argv) {
  CLI::App app{"", "planner_bench"};
  rig::cli::configure(app,
                      "usage: planner_bench [--out FILE] [--sizes N,N] [--seeds N] [--blockages N]\n"
                      "                     [--large-seeds N] [--large-blockages N] [--repair-budget F] [--reps N]\n"
                      "DP D* Lite re-planning (the PFS global mode) against A* from scratch on the cell graph and on\n"
                      "the decision-point graph, on generated maps with blockages discovered one at a time.\n",
                      "");
  const auto positive = [](const std::string& placeholder) {
    return rig::cli::number_form<int>(placeholder, "a positive integer", [](int n) { return n >= 1; });
  };
  app.add_option("--out", o.out_path, "results file (default planning_host/bench/RESULTS.txt)")->type_name("FILE");
  app.add_option("--sizes", o.sizes, "map sides in cells (default 1024,4096)")->delimiter(',')->type_name("N,N");
  rig::cli::add_converted(app, "--seeds", o.seeds, positive("N"), "maps per size up to 1024 (default 3)");
  rig::cli::add_converted(app, "--blockages", o.blockages, positive("N"), "blockages per route up to 1024 (default 20)");
  rig::cli::add_converted(app, "--large-seeds", o.large_seeds, positive("N"), "maps per larger size (default 2)");
  rig::cli::add_converted(app, "--large-blockages", o.large_blockages, positive("N"),
                          "blockages per route on larger maps (default 10)");
  rig::cli::add_converted(app, "--repair-budget", o.repair_budget,
                          rig::cli::number_form<double>("F", "a positive number", [](double f) { return f > 0; }),
                          "DP D* Lite's repair budget, a fraction of a search from scratch (default 0.125)");
  rig::cli::add_converted(app, "--reps", o.reps, positive("N"), "repetitions; each time is the minimum (default 3)");
  return rig::cli::parse(app, argc, argv, 1);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (const auto status = parse_options(o, argc, argv)) return *status;
  std::string report =
      "planner_bench: PFS global mode, DP D* Lite (incremental, decision-point graph) vs A* from scratch (cell graph, "
      "decision-point graph) and D* Lite on the cell graph, same run\n"
      "maps: generated lattice, spacing 3 cells, 10% segments missing; blockages discovered one at a time along the "
      "route; times: minimum of " +
      std::to_string(o.reps) + " repetitions; DP D* Lite repair budget " + std::to_string(o.repair_budget).substr(0, 5) +
      " of a search from scratch\n\n";
  std::string log;
  for (const int side : o.sizes) {
    const int seeds = o.large(side) ? o.large_seeds : o.seeds;
    const int blockages = o.large(side) ? o.large_blockages : o.blockages;
    Sums t;
    for (int seed = 1; seed <= seeds; ++seed) {
      const Scenario sc = best_of(side, static_cast<std::uint64_t>(seed), blockages, o.reps, o.repair_budget);
      for (std::size_t i = 0; i < sc.rounds.size(); ++i) {
        add(t, sc.rounds[i], static_cast<std::uint64_t>(seed), i);
        log += round_line(side, static_cast<std::uint64_t>(seed), i, sc.rounds[i]);
      }
      t.memory = sc.memory;
      std::cerr << "planner_bench: " << side << " seed " << seed << " done\n";
    }
    report += std::to_string(seeds) + " seeds x " + std::to_string(blockages) + " blockages on " + summary(side, t);
  }
  report += "per search:\n" + log;
  std::cout << report;
  std::ofstream out(o.out_path);
  if (!out || !(out << report).flush()) {
    std::cerr << "planner_bench: cannot write " << o.out_path << "\n";
    return 1;
  }
  std::cout << "written to " << o.out_path << "\n";
  return 0;
}
