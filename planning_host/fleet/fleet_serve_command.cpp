#include "planning_host/fleet/fleet_serve_command.hpp"

#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>

#include "link/candump_log.hpp"
#include "link/endpoint_loop.hpp"
#include "link/fleet_link.hpp"
#include "link/host_link.hpp"
#include "link/link_thread.hpp"
#include "link/socketcan_transport.hpp"
#include "planning_host/console/console_cli.hpp"
#include "planning_host/console/truth_tail.hpp"
#include "planning_host/fleet/fleet_command.hpp"
#include "planning_host/fleet/fleet_console.hpp"
#include "planning_host/fleet/fleet_report.hpp"
#include "planning_host/fleet/fleet_serve.hpp"
#include "planning_host/planner_cli.hpp"
#include "planning_host/serve_loop.hpp"
#include "util/cli.hpp"
#include "util/exit_status.hpp"
#include "util/stop_signal.hpp"

namespace rig::planning::fleet {
namespace {

constexpr int kBadInput = code(ExitStatus::BadInput);

struct Options {
  std::string iface, map_path, history_path, report_path, auth_key_path;
  std::vector<RobotTask> robots;
  ConsoleCliOptions console;
  std::vector<std::pair<std::string, std::string>> truths;  // --console-truth NAME:FILE
  PlannerConfig config;
  double timeout_s = 600;
  double leave_after_s = static_cast<double>(kDefaultLeaveAfter_us) / 1e6;
  bool quiet = false;
};

void add_options(CLI::App& app, Options& o) {
  cli::configure(app,
                 "usage: planning_host fleet-serve --iface IFACE --map FILE --robot NAME:X,Y,D:X,Y[,D]... [options]\n"
                 "\n"
                 "One planning host for several robots on one bus: the k-th --robot is control host node k\n"
                 "(1..15), each with its own planner (DEQ_P/DEQ_E), session and history findings; the routes\n"
                 "come from the fleet's prioritised plan, each step handed out only once the robots that held\n"
                 "its cells before have left them; a blockage one robot finds re-plans the fleet around it.\n"
                 "A robot whose link is down for --leave-after seconds has left: its body stays an obstacle\n"
                 "where it was last known and the others are planned around it; when its link is up again it\n"
                 "is back and planned with them. Runs until every robot is at its goal or has left.\n"
                 "planning_host/fleet/README.md\n",
                 exit_status_footer({{ExitStatus::Ok, "every robot at its goal"},
                                     {ExitStatus::Unreachable, "the fleet cannot be planned"},
                                     {ExitStatus::BadInput, "bad input"}, {ExitStatus::NotDone, "timeout"},
                                     {ExitStatus::CanFailure, "CAN failure"},
                                     {ExitStatus::PeerGone, "every robot still in the fleet at its goal, but some left"}}));
  app.add_option("--iface", o.iface, "SocketCAN interface (vcan0, vxcan0, can0)")->type_name("IFACE")->required();
  app.add_option("--map", o.map_path, "route map (maps/*.map format), the planner's knowledge")->type_name("FILE")->required();
  cli::add_repeated(app, "--robot", o.robots, robot_form(), "a robot: name, start, goal; the k-th is node k")->required();
  app.add_option("--history", o.history_path, "the shared history map: loaded at start (missing = empty), saved on findings")
      ->type_name("FILE");
  app.add_option("--report", o.report_path, "a JSON run report (per robot: outcome, present, reports, link), at the end")
      ->type_name("FILE");
  cli::add_converted(app, "--timeout", o.timeout_s, cli::number_form<double>("S", "seconds > 0", [](double t) { return t > 0; }),
                     "give up after S seconds (default 600)");
  cli::add_converted(app, "--leave-after", o.leave_after_s,
                     cli::number_form<double>("S", "seconds > 0", [](double t) { return t > 0; }),
                     "a robot whose link is down this long has left the fleet (default 15)");
  add_auth_key_option(app, o.auth_key_path);
  app.add_flag("--quiet", o.quiet, "no event log on stderr");
  add_console_options(app, o.console, RIG_CONSOLE_WEB_DIR);
  cli::add_repeated(app, "--console-truth", o.truths,
                    {"NAME:FILE", "NAME:FILE (a robot's name, its truth file)",
                     [](const std::string& t) -> std::optional<std::pair<std::string, std::string>> {
                       const auto c = t.find(':');
                       if (c == std::string::npos || c == 0 || c + 1 == t.size()) return std::nullopt;
                       return std::pair{t.substr(0, c), t.substr(c + 1)};
                     }},
                    "robot NAME's truth file (the form of firmware_sim robot --pose-file): the console\n"
                    "draws its true pose in the robot's colour beside the planner's belief (repeatable)");
}

// The console (console_cli.hpp) and what the loop keeps for it.
struct Console : ConsoleEndpoint {
  explicit Console(const FleetServer& fleet) : view(fleet) {}
  FleetConsoleView view;
  std::vector<std::pair<std::size_t, std::unique_ptr<TruthTail>>> truths;  // robot index, its truth file
};

std::optional<std::string> start_console(const Options& o, const route::RouteMap& map, const FleetServer& fleet,
                                         Console& c, std::FILE* log) {
  for (const auto& [name, path] : o.truths) {
    std::size_t i = 0;
    while (i < fleet.size() && fleet.spec(i).name != name) ++i;
    if (i == fleet.size()) return "--console-truth " + name + ":" + path + ": no robot " + name + " in the fleet";
    c.truths.emplace_back(i, std::make_unique<TruthTail>(path));
  }
  return start_serve_console(o.console, fleet_map_message(map, fleet), c,
                             console_token_beside({o.report_path, o.history_path}), log, "[fleet]");
}

// The fleet's run as the serve loop (serve_loop.hpp) drives it.
class FleetRun final : public ServedRun {
 public:
  FleetRun(FleetServer& fleet, link::ThreadedFleetLink& link, Console* console)
      : fleet_(fleet), link_(link), console_(console) {}

  void deliver(std::uint64_t max_wait_us) override { link_.deliver(max_wait_us); }
  void deliver_for(std::uint64_t us) override { link_.deliver_for(us); }
  OperatorAnswer operate(const OperatorCommand& c) override { return fleet_.operate(c); }
  void pump(std::uint64_t now_us) override { fleet_.pump(now_us); }
  void take_truth() override {
    for (const auto& [i, tail] : console_->truths) console_->view.set_truth(i, tail->latest());
  }
  void update_console(std::uint64_t now_us) override { console_->view.update(fleet_, &link_, now_us, console_->hub); }
  const HistoryMap& history() const override { return fleet_.history(); }
  std::string status_line() const override { return fleet_.status_line(); }
  bool finished() const override { return fleet_.finished(); }
  // Every robot's control host still here (not left).
  bool asked_since_last_report() const override {
    for (std::size_t i = 0; i < fleet_.size(); ++i)
      if (!fleet_.left(i) && !fleet_.server(i).asked_since_last_report()) return false;
    return true;
  }

 private:
  FleetServer& fleet_;
  link::ThreadedFleetLink& link_;
  Console* console_;  // nullptr without --console
};

int bad(const std::string& what) {
  std::cerr << "planning_host fleet-serve: " << what << "\n";
  return kBadInput;
}


}  // namespace

int run_fleet_serve_command(const std::vector<std::string>& args) {
  Options o;
  CLI::App app{"", "planning_host fleet-serve"};
  add_options(app, o);
  if (const auto status = cli::parse(app, args, kBadInput)) return *status;
  if (o.robots.size() > link::kMaxNodeId) return bad("at most 15 robots (node ids 1..15)");
  // One planner epoch for every node's session (PROTOCOL.md §11.4, §14): the MAC covers the
  // CAN id, so the sessions' freshness values never meet.
  std::optional<link::HostAuth> auth;
  if (auto err = link::prepare_host_auth(o.auth_key_path, link::Role::Planner, 1, auth)) return bad(*err);
  auto loaded = route::RouteMap::load(o.map_path);
  if (auto* e = std::get_if<route::MapError>(&loaded)) return bad(e->to_string());
  HistoryMap history;
  if (auto err = load_start_history(o.history_path, history)) return bad(*err);
  std::vector<FleetRobotSpec> specs;
  for (std::size_t k = 0; k < o.robots.size(); ++k)
    specs.push_back({o.robots[k].name, static_cast<std::uint8_t>(k + 1), o.robots[k].start, o.robots[k].goal});
  if (!o.truths.empty() && !o.console.on()) return bad("--console-truth needs --console: only the console draws the truth");
  std::FILE* log = o.quiet ? nullptr : stderr;
  FleetServer fleet(std::get<route::RouteMap>(loaded), std::move(history), specs, o.config, log);
  fleet.set_leave_after(static_cast<std::uint64_t>(o.leave_after_s * 1e6));
  if (auto err = fleet.begin()) return bad(*err);
  std::unique_ptr<Console> console;
  if (o.console.on()) {
    console = std::make_unique<Console>(fleet);
    if (auto err = start_console(o, std::get<route::RouteMap>(loaded), fleet, *console, log)) return bad(*err);
  }

  link::SocketCanTransport can(
      link::SocketCanOptions{.interface = o.iface, .filters = {link::to_id_filter(link::kPlannerRxFilter)}});
  if (!can.is_open()) {
    std::cerr << "planning_host fleet-serve: " << can.open_error() << "\n";
    return code(ExitStatus::CanFailure);
  }
  // The sessions run on a thread of their own (link/link_thread.hpp): they keep
  // acknowledging the control hosts while this thread plans the fleet.
  auto link = std::make_unique<link::ThreadedFleetLink>(can);
  const std::uint16_t epoch = auth ? auth->epoch : link::epoch_from_clock(link::realtime_now_us());
  for (std::size_t i = 0; i < fleet.size(); ++i) {
    link::LinkConfig config{.local_epoch = epoch};
    if (auth) config.auth = auth->key;
    const std::string err = link->add_node(specs[i].node, fleet.server(i), config);
    if (!err.empty()) return bad("robot " + specs[i].name + ": " + err);
    fleet.attach(i, *link->session(specs[i].node));
  }
  link->set_conflict_handler([log](std::uint8_t node, const std::string& message) {
    if (log) std::fprintf(log, "[fleet] node %d: %s\n", node, message.c_str());
  });
  link->start();
  util::catch_stop_signals();
  if (log)
    std::fprintf(log, "[fleet] serving %zu robots on %s (nodes 1..%zu, epoch %u%s)\n", fleet.size(), o.iface.c_str(),
                 fleet.size(), epoch, auth ? ", authenticated" : "");
  const std::uint64_t t0 = link::monotonic_now_us();
  FleetRun run(fleet, *link, console.get());
  const ServeEnd end = serve_loop(run, {.command = "planning_host fleet-serve", .tag = "[fleet]",
                                        .history_path = o.history_path, .timeout_s = o.timeout_s, .log = log,
                                        .console = console ? &console->hub : nullptr},
                                  t0);
  const char* outcome = "timeout";
  int status = code(ExitStatus::NotDone);
  if (end == ServeEnd::Finished) {
    bool some_left = false;
    for (std::size_t i = 0; i < fleet.size(); ++i) some_left = some_left || fleet.left(i);
    outcome = fleet.unreachable() ? "unreachable" : some_left ? "left" : "goal";
    status = code(fleet.unreachable() ? ExitStatus::Unreachable : some_left ? ExitStatus::PeerGone : ExitStatus::Ok);
    if (log) {
      for (std::size_t i = 0; i < fleet.size(); ++i)
        std::fprintf(log, "[fleet] robot %s: %s at %s\n", specs[i].name.c_str(),
                     fleet.at_goal(i) ? "goal reached" : fleet.left(i) ? "left the fleet, last known" : "not at its goal",
                     route::to_string(fleet.planner(i).present_state()).c_str());
      if (fleet.unreachable()) std::fprintf(log, "[fleet] %s\n", fleet.unreachable_reason().c_str());
    }
  } else if (end == ServeEnd::TimedOut) {
    std::cerr << "planning_host fleet-serve: not every robot at its goal after " << o.timeout_s << " s ("
              << fleet.status_line() << ")\n";
  }
  if (util::stop_requested()) outcome = "stopped";
  if (!o.report_path.empty())
    std::ofstream(o.report_path) << fleet_report_json(outcome, fleet, *link, auth.has_value(),
                                                      static_cast<double>(link::monotonic_now_us() - t0) / 1e6);
  return status;
}

}  // namespace rig::planning::fleet
