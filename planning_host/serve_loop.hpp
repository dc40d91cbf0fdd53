// serve_loop: the loop of the planning host's serve commands, once, with what differs
// between one robot (`planning_host serve`) and a fleet (`planning_host fleet-serve`) as
// the hooks of a ServedRun. Each round: the link thread's deliveries, the operator's
// commands from the console, the planner's pump, the live view, the console's view, the
// history map saved
// when it has grown, a status line every second; at the end of the run it stays until
// every control host has asked for more after its last report (at most
// PlannerLinkServer::kLastRequestWait_us), then lets the last acknowledgements go out.
// It also holds the two start-up steps both commands take: --history and the console.
//
// Runs on the planner's thread; allocates only what the hooks do. Ends on SIGTERM/SIGINT
// (util/stop_signal.hpp; the command installs the handler).
#pragma once

#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>

#include "planning_host/console/console_cli.hpp"
#include "planning_host/history_map.hpp"
#include "planning_host/link_server.hpp"

namespace rig::planning {

// One serve command's run as the loop drives it.
class ServedRun {
 public:
  virtual ~ServedRun() = default;
  // Waits at most max_wait_us for what the link thread delivered and hands it on.
  virtual void deliver(std::uint64_t max_wait_us) = 0;
  // Delivers for `us`, whatever arrives (the last acknowledgements before leaving the bus).
  virtual void deliver_for(std::uint64_t us) = 0;
  virtual OperatorAnswer operate(const OperatorCommand& c) = 0;
  virtual void pump(std::uint64_t now_us) = 0;
  // Publishes the console's view as of now_us (called only with a console): each round
  // after take_truth(), and once more when the loop ends.
  virtual void update_console(std::uint64_t now_us) = 0;
  // Takes the robots' true poses in for the console's next view (their truth files).
  virtual void take_truth() {}
  // Publishes what is new to the live view (--foxglove), if there is one: each round after
  // pump(), and once more when the loop ends.
  virtual void publish_live() {}
  virtual const HistoryMap& history() const = 0;
  virtual std::string status_line() const = 0;
  // The run is over (the goal, unreachable, the operator quit): the loop ends it.
  virtual bool finished() const = 0;
  // Every control host still in the run has asked for more since its last report.
  virtual bool asked_since_last_report() const = 0;
  // Called once a round after the status line: true while the rig waits for its operator
  // (serve --interactive at the goal), which neither ends the run nor times it out.
  virtual bool holds_for_operator() { return false; }
};

struct ServeLoopConfig {
  const char* command = "";  // "planning_host serve": the prefix of its error lines
  const char* tag = "";      // "[plan]": the prefix of its log lines
  std::string history_path;  // --history: saved whenever it has grown ("" = not saved)
  double timeout_s = 600;    // --timeout
  std::FILE* log = nullptr;  // the event log (nullptr: --quiet)
  ConsoleHub* console = nullptr;  // the console's hub; nullptr without a console
};

enum class ServeEnd {
  Finished,  // finished(), after the end-of-run wait
  TimedOut,  // --timeout passed (the command's message names the state)
  Stopped,   // SIGTERM or SIGINT
};

// Runs until the run has finished, the timeout or a stop signal; t0_us: the run's start
// (monotonic). Then publishes the console's last view (a second on, so every rate drops out).
ServeEnd serve_loop(ServedRun& run, const ServeLoopConfig& config, std::uint64_t t0_us);

// --history FILE at start: its map, an empty one when path is "" or FILE is missing;
// otherwise the reason, naming the file and line.
std::optional<std::string> load_start_history(const std::string& path, HistoryMap& out);

// start_console (console_cli.hpp), then "TAG console: URL (its token: FILE)" on the log.
std::optional<std::string> start_serve_console(const ConsoleCliOptions& o, std::string welcome, ConsoleEndpoint& c,
                                               const std::string& default_token_out, std::FILE* log,
                                               const char* tag);

}  // namespace rig::planning
