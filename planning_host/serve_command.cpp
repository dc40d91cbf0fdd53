#include "planning_host/serve_command.hpp"

#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>

#include "link/link_thread.hpp"
#include "planning_host/console/console_cli.hpp"
#include "planning_host/console/console_view.hpp"
#include "planning_host/link_server.hpp"
#include "planning_host/live_view.hpp"
#include "planning_host/planner.hpp"
#include "planning_host/planner_cli.hpp"
#include "planning_host/serve_loop.hpp"
#include "planning_host/serve_report.hpp"
#include "route/route_cli.hpp"
#include "util/exit_status.hpp"
#include "util/stop_signal.hpp"

namespace rig::planning {

namespace {

const char* const kServeDescription =
    "usage: planning_host serve --iface IFACE --map FILE --from X,Y,D --to X,Y,D [options]\n"
    "\n"
    "Runs the planner behind the CAN data channel: answers the control host's requests for\n"
    "actions from DEQ_E, takes in its execution reports, re-plans after failures, until\n"
    "the robot has reached the goal. Either host may start first.\n";
const std::string kServeFooter = exit_status_footer(
    {{ExitStatus::Ok, "goal reached"}, {ExitStatus::Unreachable, "unreachable"}, {ExitStatus::BadInput, "bad input"},
     {ExitStatus::NotDone, "timeout (or quit before the goal)"}, {ExitStatus::CanFailure, "CAN failure"}});
constexpr int kBadInput = code(ExitStatus::BadInput);

int bad(const std::string& what) {
  std::cerr << "planning_host serve: " << what << "\n";
  return kBadInput;
}

struct ServeOptions {
  std::string iface, map_path, history_path, journal_path, trace_path, report_path, auth_key_path;
  ConsoleCliOptions console;
  std::string truth_log;
  std::string foxglove;  // --foxglove ADDR:PORT ("" = none)
  std::optional<route::State> from, to;
  PlannerConfig config;
  int node = 1;
  double timeout_s = 600;
  bool quiet = false;
  bool fd = false;  // --fd: CAN FD
  bool interactive = false;
};

void add_serve_options(CLI::App& app, ServeOptions& o) {
  cli::configure(app, kServeDescription, kServeFooter);
  app.add_option("--iface", o.iface, "SocketCAN interface (vcan0, vxcan0, can0)")->type_name("IFACE")->required();
  cli::add_converted(app, "--node", o.node,
                     cli::number_form<int>("N", "1..15", [](int n) { return n >= 1 && n <= link::kMaxNodeId; }),
                     "the control host's node id, 1..15 (default 1)");
  app.add_option("--map", o.map_path, "route map (maps/*.map format), the planner's knowledge")
      ->type_name("FILE")->required();
  cli::add_converted(app, "--from", o.from, route::state_form(), "the robot's present state")->required();
  cli::add_converted(app, "--to", o.to, route::state_form(), "the goal state (a decision point)")->required();
  cli::add_converted(app, "--mode", o.config.mode, plan_mode_form(),
                     "plan the whole route first (default), or stream a prefix");
  cli::add_converted(app, "--criterion", o.config.criterion, criterion_form(),
                     "manhattan (default), euclidean, fewest-turns");
  app.add_option("--history", o.history_path, "history map: loaded at start (missing = empty), saved on findings")
      ->type_name("FILE");
  app.add_option("--journal", o.journal_path, "write-ahead journal; if it exists, resume from it (restart)")
      ->type_name("FILE");
  app.add_option("--trace-json", o.trace_path, "the planner's trace events (planning_host/TRACE.md), at the end")
      ->type_name("FILE");
  app.add_option("--report", o.report_path, "a JSON run report (outcome, counters, link statistics), at the end")
      ->type_name("FILE");
  cli::add_converted(app, "--timeout", o.timeout_s,
                     cli::number_form<double>("S", "seconds > 0", [](double t) { return t > 0; }),
                     "give up after S seconds (default 600)");
  add_auth_key_option(app, o.auth_key_path);
  app.add_flag("--fd", o.fd,
               "CAN FD: every link frame a CAN FD frame, 64-byte frames for large messages\n"
               "(link/PROTOCOL.md section 15); the interface's MTU must be 72 and the\n"
               "control host must use --fd too. Off by default (classic CAN)");
  app.add_flag("--quiet", o.quiet, "no event log on stderr");
  add_console_options(app, o.console, RIG_CONSOLE_WEB_DIR);
  app.add_flag("--ask-operator", o.config.ask_operator,
               "abnormal states ask the operator on the console and wait for the answer (goal\n"
               "unreachable, an estimate wider than one cell, the robot lost, a second failure\n"
               "at one place); needs --console. Without it the planner decides alone, and a\n"
               "failure that teaches nothing (no finding: target-not-ahead, an interrupted or\n"
               "untrusted report) is tried from the same state 3 times in all; then the run\n"
               "ends unreachable, naming the state and the action");
  app.add_flag("--interactive", o.interactive,
               "at the goal (or unreachable) keep the rig up: the operator gives the next goal\n"
               "on the console (goal X,Y,D) until `quit`; needs --console");
  app.add_option("--console-truth", o.truth_log,
                 "the robot's truth file (firmware_sim robot --pose-file): the console draws the\n"
                 "simulator's true pose as 'truth', beside the planner's belief, and the real\n"
                 "world's edits in a 'world' panel")
      ->type_name("FILE");
  add_live_view_option(app, o.foxglove);
}

// The console (console_cli.hpp) and what the planner's thread keeps for it.
struct Console : ConsoleEndpoint {
  ConsoleView view;
  std::unique_ptr<TruthTail> truth;  // when the robot offers its truth log
};

std::optional<std::string> start_console(const ServeOptions& o, const route::RouteMap& map, Console& c,
                                         std::FILE* log) {
  if (!o.truth_log.empty()) c.truth = std::make_unique<TruthTail>(o.truth_log);
  return start_serve_console(o.console, map_message(map), c,
                             console_token_beside({o.trace_path, o.journal_path, o.report_path, o.history_path}),
                             log, "[plan]");
}

// One robot's run as the serve loop (serve_loop.hpp) drives it.
class OneRobotRun final : public ServedRun {
 public:
  OneRobotRun(Planner& planner, PlannerLinkServer& server, link::ThreadedHostLink& host, Console* console,
              PlannerLiveView* live, bool interactive, std::FILE* log)
      : planner_(planner), server_(server), host_(host), console_(console), live_(live), interactive_(interactive),
        log_(log) {}

  void deliver(std::uint64_t max_wait_us) override { host_.deliver(max_wait_us); }
  void deliver_for(std::uint64_t us) override { host_.deliver_for(us); }
  OperatorAnswer operate(const OperatorCommand& c) override { return server_.operate(c); }
  void pump(std::uint64_t now_us) override { server_.pump(now_us); }
  void take_truth() override {
    if (console_->truth) console_->view.set_truth(console_->truth->latest());
  }
  void publish_live() override {
    if (live_) live_->publish(planner_.trace());
  }
  void update_console(std::uint64_t now_us) override {
    console_->view.update(planner_, server_, &host_.session(), now_us, console_->hub);
  }
  const HistoryMap& history() const override { return planner_.history(); }
  std::string status_line() const override { return server_.status_line(); }
  bool finished() const override { return server_.finished() || server_.quit_requested(); }
  bool asked_since_last_report() const override { return server_.asked_since_last_report(); }
  // --interactive: at the goal (or unreachable) the rig waits for the operator's next goal
  // or quit; the wait is logged once per goal.
  bool holds_for_operator() override {
    if (!interactive_ || server_.quit_requested()) return false;
    if (server_.finished() && !announced_ && log_)
      std::fprintf(log_, "[plan] %s; interactive: waiting for the operator's next goal (goal X,Y,D) or quit\n",
                   planner_.status() == PlannerStatus::AtGoal ? ("goal reached: " + route::to_string(planner_.present_state())).c_str()
                                                              : ("goal unreachable: " + planner_.unreachable_reason()).c_str());
    announced_ = server_.finished();
    return true;
  }

 private:
  Planner& planner_;
  PlannerLinkServer& server_;
  link::ThreadedHostLink& host_;
  Console* console_;  // nullptr without --console
  PlannerLiveView* live_;  // nullptr without --foxglove
  bool interactive_;
  std::FILE* log_;
  bool announced_ = false;  // interactive: this goal's end was logged
};

}  // namespace

int run_serve_command(const std::vector<std::string>& args) {
  ServeOptions o;
  CLI::App app{"", "planning_host serve"};
  add_serve_options(app, o);
  if (const auto status = cli::parse(app, args, kBadInput)) return *status;
  std::optional<link::HostAuth> auth;
  if (auto err = link::prepare_host_auth(o.auth_key_path, link::Role::Planner, static_cast<std::uint8_t>(o.node), auth))
    return bad(*err);
  auto loaded = route::RouteMap::load(o.map_path);
  if (auto* e = std::get_if<route::MapError>(&loaded)) return bad(e->to_string());
  PlanJournal journal;
  std::vector<JournalEvent> replay;
  if (!o.journal_path.empty())
    if (auto err = journal.open(o.journal_path, replay)) return bad(*err);
  // A resumed run plans from the history it started with (kept in the journal); the file
  // has grown by this run's own findings, which the replay finds again.
  HistoryMap history;
  if (!replay.empty()) {
    auto h = HistoryMap::parse(initial_history_text(replay), o.journal_path);
    if (auto* e = std::get_if<route::MapError>(&h)) return bad(e->to_string());
    history = std::get<HistoryMap>(std::move(h));
  } else if (auto err = load_start_history(o.history_path, history)) {
    return bad(*err);
  }
  if (o.interactive && !o.console.on())
    return bad("--interactive needs --console: the next goal and quit come from the operator");
  if (!o.truth_log.empty() && !o.console.on())
    return bad("--console-truth needs --console: only the console draws the truth");
  if (o.config.ask_operator && !o.console.on())
    return bad("--ask-operator needs --console: nobody could answer the planner's questions");
  std::FILE* log = o.quiet ? nullptr : stderr;
  std::unique_ptr<Console> console;
  if (o.console.on()) {
    console = std::make_unique<Console>();
    if (auto err = start_console(o, std::get<route::RouteMap>(loaded), *console, log)) return bad(*err);
  }
  std::unique_ptr<PlannerLiveView> live;
  if (!o.foxglove.empty()) {
    live = std::make_unique<PlannerLiveView>();
    if (auto err = live->start(o.foxglove, console ? console->token_file : "", std::get<route::RouteMap>(loaded)))
      return bad(*err);
    if (log) std::fprintf(log, "[plan] live view: %s (foxglove.websocket.v1)\n", live->url().c_str());
  }
  Planner planner(std::get<route::RouteMap>(std::move(loaded)), std::move(history), o.config);
  PlannerLinkServer server(planner, o.journal_path.empty() ? nullptr : &journal, log);
  if (auto err = server.begin(*o.from, *o.to, replay)) return bad(*err);

  // The session runs on a thread of its own (link_thread.hpp): it keeps acknowledging the
  // control host while this thread plans and journals on what it delivered.
  auto host = std::make_unique<link::ThreadedHostLink>(o.iface, link::Role::Planner, static_cast<std::uint8_t>(o.node),
                                                      server, auth, o.fd);
  if (!host->ok()) {
    std::cerr << "planning_host serve: " << host->error() << "\n";
    return code(ExitStatus::CanFailure);
  }
  server.attach(host->session());
  host->start();
  server.set_interactive(o.interactive);

  util::catch_stop_signals();
  const std::uint64_t t0 = link::monotonic_now_us();
  if (log) std::fprintf(log, "[plan] serving on %s (node %d, epoch %u%s)\n", o.iface.c_str(), o.node, host->epoch(),
                        auth ? ", authenticated" : "");
  OneRobotRun run(planner, server, *host, console.get(), live.get(), o.interactive, log);
  const ServeEnd end = serve_loop(run, {.command = "planning_host serve", .tag = "[plan]", .history_path = o.history_path,
                                        .timeout_s = o.timeout_s, .log = log, .console = console ? &console->hub : nullptr},
                                  t0);
  const char* outcome = "timeout";
  int status = code(ExitStatus::NotDone);
  if (end == ServeEnd::Finished) {
    const bool goal = planner.status() == PlannerStatus::AtGoal;
    const bool unreachable = planner.status() == PlannerStatus::Unreachable;
    outcome = goal ? "goal" : unreachable ? "unreachable" : "quit";
    status = code(goal ? ExitStatus::Ok : unreachable ? ExitStatus::Unreachable : ExitStatus::NotDone);
    if (log) std::fprintf(log, "[plan] %s%s\n", goal ? ("goal reached: " + route::to_string(planner.present_state())).c_str()
                                               : unreachable ? ("goal unreachable: " + planner.unreachable_reason()).c_str()
                                                             : ("the operator quit at " + route::to_string(planner.present_state())).c_str(),
                          server.quit_requested() ? " (the operator quit)" : "");
  } else if (end == ServeEnd::TimedOut) {
    std::cerr << "planning_host serve: no goal after " << o.timeout_s << " s (" << server.status_line() << ")\n";
  }
  if (util::stop_requested()) { outcome = "stopped"; status = code(ExitStatus::NotDone); }
  const double elapsed = static_cast<double>(link::monotonic_now_us() - t0) / 1e6;
  if (!o.trace_path.empty()) {
    std::ofstream t(o.trace_path);
    t << to_json(planner.trace()) << "\n";
  }
  if (log) std::fprintf(log, "[plan] transport counters: %s\n", link::describe_socketcan_counters(host->transport_counters()).c_str());
  if (!o.report_path.empty())
    std::ofstream(o.report_path) << serve_report_json(outcome, planner, server, host->session().snapshot(),
                                                      host->transport_counters(), elapsed);
  return status;
}

}  // namespace rig::planning
