// link_demo: two link endpoints over real SocketCAN — a planner and a control host —
// exchange a stream of action assignments and execution reports (plus, optionally, one
// large map update), printing link events and, at the end, both endpoints' counters.
// Exit 0 when every report came back in order, 1 otherwise, 2 on bad usage.

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "link/candump_log.hpp"
#include "link/describe.hpp"
#include "link/endpoint_loop.hpp"
#include "link/session.hpp"
#include "link/socketcan_transport.hpp"
#include "tools/link_print.hpp"
#include "util/cli.hpp"
#include "util/stop_signal.hpp"

namespace {

using namespace rig::link;

const char* const kDescription =
    "usage: link_demo [--iface IF] [--peer-iface IF] [--node N] [--messages N]\n"
    "                 [--large BYTES] [--frames] [--record FILE] [--timeout S]\n"
    "  Runs a planner endpoint on --iface (default vcan0) and a control-host endpoint on\n"
    "  --peer-iface (default: the same interface; e.g. the far end of a vxcan pair), both\n"
    "  over SocketCAN. The planner assigns --messages actions (default 20), the control\n"
    "  host answers each with an execution report; --large sends one map update of BYTES\n"
    "  (<= 4096) first. Prints link events, then both endpoints' counters.\n";
const char* const kFooter = "exit: 0 all reports received in order; 1 not; 2 bad usage or no interface\n";
constexpr int kBadUsage = 2;

struct Options {
  std::string iface = "vcan0";
  std::string peer_iface;
  int node = 3;
  int messages = 20;
  int large = 0;
  bool frames = false;
  std::string record;
  double timeout_s = 30;
};

void add_options(CLI::App& app, Options& o) {
  rig::cli::configure(app, kDescription, kFooter);
  app.add_option("--iface", o.iface, "the planner endpoint's SocketCAN interface (default vcan0)")->type_name("IF");
  app.add_option("--peer-iface", o.peer_iface, "the control host endpoint's interface (default: --iface)")
      ->type_name("IF");
  rig::cli::add_converted(app, "--node", o.node, rig::cli::range_form<int>("N", 1, kMaxNodeId),
                          "the control host's node id (default 3)");
  rig::cli::add_converted(app, "--messages", o.messages, rig::cli::range_form<int>("N", 0, 100000),
                          "actions the planner assigns (default 20)");
  rig::cli::add_converted(app, "--large", o.large,
                          rig::cli::range_form<int>("BYTES", 0, static_cast<int>(kMaxLargeMessage)),
                          "send one map update of BYTES first (default 0: none)");
  app.add_flag("--frames", o.frames, "also print every received frame (decoded, as tools/candecode does)");
  app.add_option("--record", o.record, "write the planner's frames (sent T, received R) as a candump -L log")
      ->type_name("FILE");
  rig::cli::add_converted(app, "--timeout", o.timeout_s, rig::cli::range_form<int>("S", 1, 3600),
                          "give up after S seconds (default 30)");
}

class Side final : public LinkListener {
 public:
  Side(const char* name, std::uint64_t t0_us) : name_(name), t0_us_(t0_us) {}
  void on_message(const AppMessage& m) override {
    received.push_back(m);
    if (verbose) std::printf("%8.3f s  %s got %s\n", elapsed(), name_, format_app_message(m).c_str());
  }
  void on_large_message(LargeKind kind, std::span<const std::uint8_t> bytes) override {
    large.assign(bytes.begin(), bytes.end());
    std::printf("%8.3f s  %s got %s, %zu bytes\n", elapsed(), name_,
                std::string(large_kind_name(kind)).c_str(), bytes.size());
  }
  void on_link_event(const LinkEvent& e) override {
    std::printf("%8.3f s  %s %s\n", elapsed(), name_, format_link_event(e).c_str());
  }
  void on_frame_dropped(const CanFrame& f, FrameError why) override {
    std::printf("%8.3f s  %s dropped %s: %s\n", elapsed(), name_,
                std::string(frame_error_name(why)).c_str(), describe_frame(f).c_str());
  }
  double elapsed() const { return static_cast<double>(monotonic_now_us() - t0_us_) / 1e6; }

  std::vector<AppMessage> received;
  std::vector<std::uint8_t> large;
  bool verbose = true;

 private:
  const char* name_;
  std::uint64_t t0_us_;
};

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"", "link_demo"};
  add_options(app, o);
  if (const auto status = rig::cli::parse(app, argc, argv, kBadUsage)) return *status;
  if (o.peer_iface.empty()) o.peer_iface = o.iface;
  rig::util::catch_stop_signals();

  const auto node = static_cast<std::uint8_t>(o.node);
  auto planner_can = std::make_unique<SocketCanTransport>(SocketCanOptions{
      .interface = o.iface, .filters = {to_id_filter(kPlannerRxFilter)}});
  auto host_can = std::make_unique<SocketCanTransport>(SocketCanOptions{
      .interface = o.peer_iface, .filters = {to_id_filter(control_host_rx_filter(node))}});
  for (const auto* can : {planner_can.get(), host_can.get()}) {
    if (!can->is_open()) {
      std::fprintf(stderr, "link_demo: %s\n", can->open_error().c_str());
      return 2;
    }
  }
  std::FILE* record_file = nullptr;
  std::optional<CandumpRecorder> recorder;
  std::optional<RecordingTransport> recording;
  FrameTransport* planner_transport = planner_can.get();
  if (!o.record.empty()) {
    record_file = std::fopen(o.record.c_str(), "w");
    if (record_file == nullptr) {
      std::fprintf(stderr, "link_demo: cannot write %s: %s\n", o.record.c_str(),
                   std::strerror(errno));
      return 2;
    }
    recorder.emplace(record_file, o.iface);
    recording.emplace(*planner_can, *recorder);
    planner_transport = &*recording;
  }

  const std::uint64_t t0 = monotonic_now_us();
  // Epochs differ per run (PROTOCOL.md: from the wall clock at 100 ms granularity).
  const std::uint16_t epoch = epoch_from_clock(realtime_now_us());
  Side planner_side("planner     ", t0), host_side("control-host", t0);
  planner_side.verbose = host_side.verbose = o.messages <= 50;
  LinkConfig pc{.role = Role::Planner, .control_host_node = node, .local_epoch = epoch};
  LinkConfig hc{.role = Role::ControlHost, .control_host_node = node,
                .local_epoch = static_cast<std::uint16_t>(epoch % 0xFFFE + 1)};
  LinkEndpoint planner(*planner_transport, planner_side, pc);
  LinkEndpoint host(*host_can, host_side, hc);
  EndpointLoop loop;
  loop.add(planner, *planner_transport);
  loop.add(host, *host_can);
  if (o.frames) {
    loop.set_frame_hook([&](std::size_t i, const CanFrame& f) {
      std::printf("%8.3f s  %s rx %s\n", planner_side.elapsed(), i == 0 ? "planner     " : "control-host",
                  describe_frame(f).c_str());
    });
  }

  std::printf("link_demo: planner on %s, control host n%d on %s; %d actions%s\n", o.iface.c_str(),
              o.node, o.peer_iface.c_str(), o.messages,
              o.large > 0 ? (", map update of " + std::to_string(o.large) + " bytes").c_str() : "");

  std::vector<std::uint8_t> map_update(static_cast<std::size_t>(o.large));
  for (std::size_t i = 0; i < map_update.size(); ++i) map_update[i] = static_cast<std::uint8_t>(i * 31 + 7);
  bool large_sent = o.large == 0;
  int assigned = 0;
  std::size_t reported = 0;
  rig::route::State s{1, 1, rig::route::Dir::E};
  std::vector<AppMessage> sent_to_host;

  const std::uint64_t timeout_us = static_cast<std::uint64_t>(o.timeout_s * 1e6);
  const bool done = loop.run_until(
      [&] {
        if (rig::util::stop_requested()) return true;
        const std::uint64_t now = monotonic_now_us();
        if (!large_sent && planner.send_large(LargeKind::MapUpdate, map_update, now) ==
                               SendStatus::Accepted) {
          large_sent = true;
        }
        while (large_sent && assigned < o.messages) {
          const ActionAssignMsg m{.action_id = static_cast<ActionId>(assigned % kActionIdModulus),
                                  .action = rig::route::Action::GoAhead,
                                  .state = s};
          if (planner.send(m, now) != SendStatus::Accepted) break;
          sent_to_host.push_back(m);
          s.x = 1 + (s.x % 60);
          ++assigned;
        }
        // The control host "executes" each assignment at once and reports success.
        while (reported < host_side.received.size()) {
          const auto* a = std::get_if<ActionAssignMsg>(&host_side.received[reported]);
          if (a == nullptr) {
            ++reported;
            continue;
          }
          ExecReportMsg r{.action_id = a->action_id, .heading = a->state.dir};
          if (host.send(r, now) != SendStatus::Accepted) break;
          ++reported;
        }
        return static_cast<int>(planner_side.received.size()) == o.messages &&
               static_cast<int>(reported) == o.messages && large_sent &&
               (o.large == 0 || host_side.large.size() == map_update.size());
      },
      timeout_us);
  loop.run_for(300'000);  // let the last acks settle so the counters read clean

  std::printf("\nplanner      (%s, epoch %u): %s\n  %s\n", o.iface.c_str(), planner.local_epoch(),
              std::string(link_state_name(planner.state())).c_str(),
              describe_counters(planner.counters()).c_str());
  std::printf("control-host (%s, epoch %u): %s\n  %s\n", o.peer_iface.c_str(), host.local_epoch(),
              std::string(link_state_name(host.state())).c_str(),
              describe_counters(host.counters()).c_str());
  if (recorder) {
    recorder->flush();
    std::fclose(record_file);
    std::printf("recorded %llu frames to %s\n",
                static_cast<unsigned long long>(recorder->lines_written()), o.record.c_str());
  }

  // Verify: the host got exactly what was assigned, the planner one report per action, in order.
  bool ok = done && !rig::util::stop_requested();
  std::string why = rig::util::stop_requested() ? "interrupted" : (!done ? "timed out" : "");
  if (ok && host_side.received != sent_to_host) {
    ok = false;
    why = "the control host received other assignments than were sent";
  }
  for (std::size_t i = 0; ok && i < planner_side.received.size(); ++i) {
    const auto* r = std::get_if<ExecReportMsg>(&planner_side.received[i]);
    if (r == nullptr || r->action_id != static_cast<ActionId>(i % kActionIdModulus)) {
      ok = false;
      why = "report " + std::to_string(i) + " out of order or not a report";
    }
  }
  if (ok && o.large > 0 && host_side.large != map_update) {
    ok = false;
    why = "the map update arrived different";
  }
  if (!ok) {
    std::fprintf(stderr, "link_demo: FAILED: %s (%zu of %d reports)\n", why.c_str(),
                 planner_side.received.size(), o.messages);
    return 1;
  }
  std::printf("link_demo: OK, %d actions assigned and reported in order%s\n", o.messages,
              o.large > 0 ? ", map update intact" : "");
  return 0;
}
