#include "planning_host/fleet/fleet_command.hpp"

#include <cstdio>
#include <iostream>
#include <optional>

#include "planning_host/fleet/fleet_planner.hpp"
#include "route/route_cli.hpp"
#include "util/cli.hpp"

namespace rig::planning::fleet {
namespace {

constexpr int kNoPlan = 1;
constexpr int kBadInput = 2;

struct Options {
  std::string map_path;
  std::vector<RobotTask> robots;
  int draw = 0;  // --robots N: seeded random tasks
  std::uint64_t seed = 1;
  std::string planner = "auto";
  int cbs_nodes = 20000;
};


void add_options(CLI::App& app, Options& o) {
  cli::configure(app,
                 "usage: planning_host fleet --map FILE (--robot NAME:X,Y,D:X,Y[,D]... | --robots N [--seed S])\n"
                 "                           [--planner auto|cbs|prioritised|alone] [--cbs-nodes N]\n"
                 "Plans several robots on one route map so that no two ever hold one cell at one tick, and\n"
                 "prints each robot's steps (ticks: one per cell driven) and what each step waits for.\n",
                 "example: planning_host fleet --map maps/etl1975.map --robot a:3,3,E:15,15 --robot b:15,3,W:3,15\n"
                 "planners: auto = CBS (optimal sum of arrivals) within --cbs-nodes, else prioritised;\n"
                 "alone = each robot as if alone (the lower bound; may conflict). planning_host/fleet/README.md\n");
  app.add_option("--map", o.map_path, "route map (maps/*.map format)")->type_name("FILE")->required();
  cli::add_repeated(app, "--robot", o.robots, robot_form(), "a robot: name, start, goal (repeatable)");
  cli::add_converted(app, "--robots", o.draw, cli::range_form<int>("N", 1, 15),
                     "N robots with seeded random starts and goals at decision points");
  cli::add_converted(app, "--seed", o.seed, cli::number_form<std::uint64_t>("S", "a number"), "seed of --robots (default 1)");
  app.add_option("--planner", o.planner, "auto (default), cbs, prioritised or alone")
      ->check(CLI::IsMember({"auto", "cbs", "prioritised", "alone"}));
  cli::add_converted(app, "--cbs-nodes", o.cbs_nodes, cli::number_form<int>("N", "a number >= 1", [](int n) { return n >= 1; }),
                     "CBS gives up after N nodes (default 20000)");
}

void print_plan(const FleetPlan& plan, const std::vector<RobotTask>& tasks) {
  const Dependencies deps = execution_dependencies(plan);
  for (std::size_t r = 0; r < tasks.size(); ++r) {
    const RobotPlan& p = plan.robots[r];
    std::cout << "robot " << tasks[r].name << "  " << route::to_string(tasks[r].start) << " -> " << to_string(tasks[r].goal)
              << ": " << p.steps.size() << " steps, arrives at tick " << p.arrival() << "\n";
    for (std::size_t k = 0; k < p.steps.size(); ++k) {
      const Step& s = p.steps[k];
      char line[128];
      std::snprintf(line, sizeof line, "  %3zu  tick %3d..%-3d  %-11s %s -> %s", k, s.start, s.end, motion_name(s.motion),
                    route::to_string(s.from).c_str(), route::to_string(s.to).c_str());
      std::cout << line;
      const auto& waits = deps[r][k];
      for (std::size_t i = 0; i < waits.size(); ++i)
        std::cout << (i ? ", " : "  after ") << tasks[static_cast<std::size_t>(waits[i].robot)].name << "#" << waits[i].step;
      std::cout << "\n";
    }
  }
}

}  // namespace

// NAME:X,Y,D:X,Y[,D], e.g. a:3,3,E:15,15
cli::ValueForm<RobotTask> robot_form() {
  return {"NAME:X,Y,D:X,Y[,D]", "NAME:X,Y,D:X,Y or NAME:X,Y,D:X,Y,D (name, start state, goal cell and heading)",
          [](const std::string& t) -> std::optional<RobotTask> {
            const auto a = t.find(':'), b = t.rfind(':');
            if (a == std::string::npos || a == 0 || b == a) return std::nullopt;
            const auto start = route::parse_state(t.substr(a + 1, b - a - 1));
            const std::string goal = t.substr(b + 1);
            if (!start) return std::nullopt;
            if (const auto g = route::parse_state(goal)) return RobotTask{t.substr(0, a), *start, {g->cell(), g->dir}};
            if (const auto c = route::parse_cell(goal)) return RobotTask{t.substr(0, a), *start, {*c, std::nullopt}};
            return std::nullopt;
          }};
}

int run_fleet_command(const std::vector<std::string>& args) {
  Options o;
  CLI::App app{"", "planning_host fleet"};
  add_options(app, o);
  if (const auto status = cli::parse(app, args, kBadInput)) return *status;
  auto bad = [](const std::string& why) {
    std::cerr << "planning_host fleet: " << why << "\n";
    return kBadInput;
  };
  if (o.robots.empty() == (o.draw == 0)) return bad("give either --robot (one or more) or --robots N");
  auto loaded = route::RouteMap::load(o.map_path);
  if (auto* e = std::get_if<route::MapError>(&loaded)) return bad(e->to_string());
  const RouteModel model(std::get<route::RouteMap>(std::move(loaded)));
  if (o.draw > 0) o.robots = draw_tasks(model, o.draw, o.seed);
  if (static_cast<int>(o.robots.size()) < o.draw)
    return bad(o.map_path + " has too few decision points for " + std::to_string(o.draw) + " robots");
  SpaceTimeSearch search(model);
  if (auto why = task_error(search, o.robots)) return bad(*why);
  FleetOptions fo;
  fo.max_cbs_nodes = static_cast<std::uint64_t>(o.cbs_nodes);
  const FleetResult result = o.planner == "cbs"           ? plan_cbs(search, o.robots, fo)
                             : o.planner == "prioritised" ? plan_prioritised(search, o.robots, fo)
                             : o.planner == "alone"       ? plan_each_alone(search, o.robots, fo)
                                                          : plan_fleet(search, o.robots, fo);
  if (!result.plan) {
    std::cerr << "planning_host fleet: no plan: " << result.error << "\n";
    return kNoPlan;
  }
  std::cout << "fleet: " << o.robots.size() << " robots on " << o.map_path << ", planner " << o.planner
            << ": sum of arrivals " << result.plan->sum_of_costs() << " ticks, makespan " << result.plan->makespan()
            << " ticks, " << result.high_level_nodes << " high-level nodes, " << result.low_level.expansions
            << " expansions\n";
  if (const auto conflict = first_conflict(*result.plan))
    std::cout << "conflict: robots " << o.robots[static_cast<std::size_t>(conflict->robot_a)].name << " and "
              << o.robots[static_cast<std::size_t>(conflict->robot_b)].name << " both hold (" << conflict->cell.x << ","
              << conflict->cell.y << ") at tick " << conflict->tick << " (planner alone ignores the others)\n";
  print_plan(*result.plan, o.robots);
  return 0;
}

}  // namespace rig::planning::fleet
