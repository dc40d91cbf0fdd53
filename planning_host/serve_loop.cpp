#include "planning_host/serve_loop.hpp"

#include <iostream>
#include <utility>
#include <variant>

#include "link/endpoint_loop.hpp"
#include "util/stop_signal.hpp"

namespace rig::planning {

namespace {

constexpr std::uint64_t kDeliverWait_us = 20'000;      // [us] longest wait for the link per round
constexpr std::uint64_t kStatusPeriod_us = 1'000'000;  // [us] between status lines
constexpr std::uint64_t kLastAcks_us = 300'000;        // [us] the last acknowledgements' time to go out

}  // namespace

ServeEnd serve_loop(ServedRun& run, const ServeLoopConfig& c, std::uint64_t t0_us) {
  std::uint64_t last_status = t0_us;
  std::size_t history_saved = run.history().entries().size();
  ServeEnd end = ServeEnd::Stopped;
  while (!util::stop_requested()) {
    run.deliver(kDeliverWait_us);
    const std::uint64_t now = link::monotonic_now_us();
    if (c.console) take_operator_commands(*c.console, [&run](const OperatorCommand& cmd) { return run.operate(cmd); });
    run.pump(now);
    run.publish_live();
    if (c.console) {
      run.take_truth();
      run.update_console(now);
    }
    if (!c.history_path.empty() && run.history().entries().size() != history_saved) {
      if (auto err = run.history().save(c.history_path)) std::cerr << c.command << ": " << *err << "\n";
      history_saved = run.history().entries().size();
    }
    if (c.log && now - last_status >= kStatusPeriod_us) {
      std::fprintf(c.log, "%s status: %s\n", c.tag, run.status_line().c_str());
      last_status = now;
    }
    if (run.holds_for_operator()) continue;  // no end and no timeout while the rig waits for its operator
    if (run.finished()) {
      // Stay until the control hosts have asked for more after their last reports (they
      // then hold nothing; leaving earlier leaves them repeating that request to nobody),
      // then let the last acknowledgements go out before leaving the bus.
      for (const std::uint64_t until = now + PlannerLinkServer::kLastRequestWait_us;
           !run.asked_since_last_report() && link::monotonic_now_us() < until;)
        run.deliver(kDeliverWait_us);
      run.deliver_for(kLastAcks_us);
      end = ServeEnd::Finished;
      break;
    }
    if (static_cast<double>(now - t0_us) > c.timeout_s * 1e6) {
      end = ServeEnd::TimedOut;
      break;
    }
  }
  run.publish_live();
  if (c.console) run.update_console(link::monotonic_now_us() + kStatusPeriod_us);
  return end;
}

std::optional<std::string> load_start_history(const std::string& path, HistoryMap& out) {
  if (path.empty()) return std::nullopt;
  auto h = HistoryMap::load(path);
  if (auto* e = std::get_if<route::MapError>(&h)) return e->to_string();
  out = std::get<HistoryMap>(std::move(h));
  return std::nullopt;
}

std::optional<std::string> start_serve_console(const ConsoleCliOptions& o, std::string welcome, ConsoleEndpoint& c,
                                               const std::string& default_token_out, std::FILE* log,
                                               const char* tag) {
  if (auto err = start_console(o, std::move(welcome), c, default_token_out)) return err;
  if (log) std::fprintf(log, "%s console: %s (its token: %s)\n", tag, c.http.url().c_str(), c.token_file.c_str());
  return std::nullopt;
}

}  // namespace rig::planning
