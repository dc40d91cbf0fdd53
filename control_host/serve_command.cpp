#include "control_host/serve_command.hpp"

#include <array>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <memory>
#include <optional>

#include "control_host/core_memory.hpp"
#include "control_host/executive.hpp"
#include "control_host/line_vision.hpp"
#include "control_host/link_action_source.hpp"
#include "control_host/link_service.hpp"
#include "control_host/remote_port.hpp"
#include "link/describe.hpp"
#include "link/host_link.hpp"
#include "route/route_cli.hpp"
#include "util/exit_status.hpp"
#include "util/file_log_sink.hpp"
#include "util/stop_signal.hpp"

namespace rig::control {

namespace {

const char* const kServeDescription =
    "usage: control_host serve --iface IFACE --robot NAME --map FILE --start X,Y,D [options]\n"
    "\n"
    "Runs the executive on the robot process NAME (firmware_sim's robot --name NAME) and\n"
    "asks the planner for its actions over the CAN data channel; reports every outcome.\n"
    "Runs until SIGTERM or SIGINT. Either host may start first.\n";
const std::string kServeFooter = exit_status_footer({{ExitStatus::Ok, "stopped by a signal"}, {ExitStatus::BadInput, "bad input"},
                                                     {ExitStatus::CanFailure, "CAN failure"}, {ExitStatus::PeerGone, "the robot went away"}});
constexpr int kBadInput = code(ExitStatus::BadInput);

// The Linux control host's link: the endpoint's poll loop on the CAN socket.
class SocketLinkDriver final : public LinkDriver {
 public:
  explicit SocketLinkDriver(link::EndpointLoop& loop) : loop_(loop) {}
  void step(std::uint64_t max_wait_us) override { loop_.step(max_wait_us); }
  std::uint64_t now_us() override { return link::monotonic_now_us(); }
  bool stop_requested() override { return util::stop_requested(); }

 private:
  link::EndpointLoop& loop_;
};

// Where the run's wall time went, one line: the ratio of simulated to wall time, then each
// stage. The executive's tick time includes the port calls it makes inside the tick; the
// port's share there is the round trips' time less the port waits outside the ticks.
void print_timing(std::FILE* to, std::uint64_t wall_us, std::uint64_t sim_us,
                  const ExecutiveStats& exec, const RemotePortStats& port,
                  const LinkService::Timing& link) {
  const double wall_s = wall_us * 1e-6, sim_s = sim_us * 1e-6;
  const std::uint64_t port_wait_us = link.outside_us > exec.total_work_us ? link.outside_us - exec.total_work_us : 0;
  const std::uint64_t port_in_tick_us = port.round_trip_us > port_wait_us ? port.round_trip_us - port_wait_us : 0;
  const std::uint64_t executive_us = exec.total_work_us > port_in_tick_us ? exec.total_work_us - port_in_tick_us : 0;
  const std::uint64_t accounted = link.link_us + link.outside_us;
  std::fprintf(to,
               "[ctrl] timing: %.2f s simulated in %.2f s wall (%.2fx real time) over %llu ticks; "
               "robot port %.2f s (%llu round trips, %.2f per tick, %llu of them Step, max %.1f ms; "
               "the link served meanwhile %.2f s), "
               "executive %.2f s, "
               "link pumping %.2f s, waiting on the link %.2f s (of it held idle for the planner %.2f s, "
               "%llu times), other %.2f s\n",
               sim_s, wall_s, wall_s > 0 ? sim_s / wall_s : 0.0, static_cast<unsigned long long>(exec.ticks),
               port.round_trip_us * 1e-6, static_cast<unsigned long long>(port.requests),
               exec.ticks ? static_cast<double>(port.requests) / static_cast<double>(exec.ticks) : 0.0,
               static_cast<unsigned long long>(port.steps), port.max_round_trip_us * 1e-3,
               link.port_wait_link_us * 1e-6, executive_us * 1e-6,
               (link.link_us - link.link_wait_us) * 1e-6, link.link_wait_us * 1e-6,
               link.held_us * 1e-6, static_cast<unsigned long long>(link.holds), wall_us > accounted ? (wall_us - accounted) * 1e-6 : 0.0);
}

int bad(const std::string& what) {
  std::cerr << "control_host serve: " << what << "\n";
  return kBadInput;
}

struct ServeOptions {
  std::string iface, robot = "rig", map_path, core_path, auth_key_path;
  std::optional<route::State> start;
  int node = 1;
  double tick_hz = 20.0;
  bool quiet = false;
  bool fd = false;  // --fd: CAN FD
};

void add_serve_options(CLI::App& app, ServeOptions& o) {
  cli::configure(app, kServeDescription, kServeFooter);
  app.add_option("--iface", o.iface, "SocketCAN interface (vcan0, vxcan1, can0)")->type_name("IFACE")->required();
  cli::add_converted(app, "--node", o.node,
                     cli::number_form<int>("N", "1..15", [](int n) { return n >= 1 && n <= link::kMaxNodeId; }),
                     "this control host's node id, 1..15 (default 1)");
  app.add_option("--robot", o.robot, "the robot's hardware port (default rig)")->type_name("NAME");
  app.add_option("--map", o.map_path, "the planner's route map (to know where a go-ahead should stop)")
      ->type_name("FILE")->required();
  cli::add_converted(app, "--start", o.start, route::state_form(), "the decision point and heading the robot stands on")
      ->required();
  cli::add_converted(app, "--tick-hz", o.tick_hz,
                     cli::number_form<double>("HZ", "0 < HZ <= 1000", [](double hz) { return hz > 0 && hz <= 1000; }),
                     "control tick [Hz] (default 20)");
  app.add_option("--core", o.core_path,
                 "core memory: the state kept across a restart (written every tick);\n"
                 "started again with the same FILE after being killed, the host\n"
                 "resumes from it (--start is then only a fallback)")
      ->type_name("FILE");
  app.add_option("--auth-key-file", o.auth_key_path,
                 "authenticate every link frame with this 16-byte key (mode 0600; the\n"
                 "planning host needs the same key); the epoch counter is kept in\n"
                 "FILE.node<N>.epoch (link/PROTOCOL.md section 11). Off by default")
      ->type_name("FILE");
  app.add_flag("--fd", o.fd,
               "CAN FD: every link frame a CAN FD frame, 64-byte frames for large messages\n"
               "(link/PROTOCOL.md section 15); the interface's MTU must be 72 and the\n"
               "planning host must use --fd too. Off by default (classic CAN)");
  app.add_flag("--quiet", o.quiet, "no event log on stderr");
}

}  // namespace

int run_serve_command(const std::vector<std::string>& args) {
  ServeOptions o;
  CLI::App app{"", "control_host serve"};
  add_serve_options(app, o);
  if (const auto status = cli::parse(app, args, kBadInput)) return *status;
  std::optional<link::HostAuth> auth;
  if (auto err = link::prepare_host_auth(o.auth_key_path, link::Role::ControlHost, static_cast<std::uint8_t>(o.node), auth))
    return bad(*err);
  auto loaded = route::RouteMap::load(o.map_path);
  if (auto* e = std::get_if<route::MapError>(&loaded)) return bad(e->to_string());
  const route::RouteMap map = std::get<route::RouteMap>(std::move(loaded));
  if (!map.is_decision_point(o.start->cell()))
    return bad("--start " + route::to_string(*o.start) + " is not a decision point of " + o.map_path);

  std::string error;
  auto port = RemoteHardwarePort::connect(o.robot, 10'000, &error);
  if (!port) {
    std::cerr << "control_host serve: " << error << "\n";
    return code(ExitStatus::PeerGone);
  }
  std::FILE* log = o.quiet ? nullptr : stderr;
  CoreMemory core;
  static CoreImage image;  // the core memory's contents (fixed size, see core_memory.hpp)
  std::optional<CoreImage> previous;
  if (!o.core_path.empty()) {
    std::string rejected;
    if (auto err = core.open(o.core_path, &previous, &rejected)) return bad(*err);
    if (!rejected.empty() && log) std::fprintf(log, "[ctrl] %s\n", rejected.c_str());
  }
  util::FileLogSink log_sink(stderr);
  LinkActionSource source(map, log ? &log_sink : nullptr);
  if (core.is_open()) source.attach_core(core, image);
  auto host = std::make_unique<link::HostLink>(o.iface, link::Role::ControlHost, static_cast<std::uint8_t>(o.node), source, auth, o.fd);
  if (!host->ok()) {
    std::cerr << "control_host serve: " << host->error() << "\n";
    return code(ExitStatus::CanFailure);
  }
  link::LinkEndpoint& endpoint = host->endpoint();
  link::EndpointLoop& loop = host->loop();
  source.attach(endpoint);

  static std::array<std::uint8_t, kMaxFrameBytes> frame;  // the camera frame buffer
  port->bind_frame_buffer(frame);  // lockstep: each Step brings the frame straight into it
  ExecutiveConfig config;
  config.tick_hz = o.tick_hz;
  Executive exec(*port, source, frame, config);
  if (!exec.ready()) {
    std::cerr << "control_host serve: " << exec.config_error() << "\n";
    return kBadInput;
  }
  exec.set_present_state(*o.start);
  // The source checks every field against its range and this map first; a rejected image
  // is not used at all (logged), and the host starts from --start as with no core.
  const RestoreResult restored = previous ? resume_from_core(*previous, source, exec, *port) : RestoreResult::Rejected;
  if (restored != RestoreResult::Rejected) {
    const route::ExecReport where = core_present_report(*previous);
    const bool was_running = restored == RestoreResult::ResumedInterrupted;
    if (log)
      std::fprintf(log, "[ctrl] resumed from core memory %s (%u writes): estimate S(%d,%d,%c) %+.2f m along%s%s\n",
                   o.core_path.c_str(), previous->writes, previous->dp_x, previous->dp_y,
                   route::dir_letter(where.heading), where.distance_since_dp_m,
                   where.position_trusted ? "" : " (untrusted)",
                   was_running ? ", an action was running" : "");
  }
  source.set_present_report(exec.present_report());
  util::catch_stop_signals();
  if (log)
    std::fprintf(log, "[ctrl] serving on %s (node %d, epoch %u%s), robot %s at %s, %.0f Hz\n",
                 o.iface.c_str(), o.node, host->epoch(), auth ? ", authenticated" : "", o.robot.c_str(),
                 route::to_string(*o.start).c_str(), o.tick_hz);
  SocketLinkDriver driver(loop);
  LinkService service(driver, source, exec, *port, core.is_open() ? &core : nullptr, image,
                      log ? &log_sink : nullptr);
  // [ms] while the robot keeps a call waiting: often enough for the link's timers (the
  // delayed Ack waits 4 ms, heartbeats go every 100 ms).
  constexpr int kPortWaitServicePeriod_ms = 2;
  port->set_wait_service(host->fd(), kPortWaitServicePeriod_ms, [&service] { service.serve_link_while_port_waits(); });
  const std::uint64_t sim_start_us = port->now_us();
  const std::uint64_t wall_start_us = link::monotonic_now_us();
  exec.run(~0ull, &service);
  const std::uint64_t wall_us = link::monotonic_now_us() - wall_start_us;
  port->flush();  // a probe of the last tick goes into the truth log
  const std::uint64_t sim_end_us = port->now_us();
  const auto& st = exec.stats();
  const auto& ls = source.stats();
  std::fprintf(stderr,
               "[ctrl] stopped: %u ok, %u failed, %u cancelled, %u discarded; %llu ticks, %llu overruns, "
               "max tick %llu us; %u assigns (%u duplicate), %u reports (%u resent), %u requests; "
               "link %llu frames sent, %llu retransmitted, %llu malformed dropped\n",
               st.actions_ok, st.actions_failed, st.actions_cancelled, st.actions_discarded,
               static_cast<unsigned long long>(st.ticks), static_cast<unsigned long long>(st.overruns),
               static_cast<unsigned long long>(st.max_work_us), ls.assigns, ls.duplicate_assigns,
               ls.reports, ls.reports_resent, ls.requests,
               static_cast<unsigned long long>(endpoint.counters().frames_sent),
               static_cast<unsigned long long>(endpoint.counters().frames_retransmitted),
               static_cast<unsigned long long>(endpoint.counters().frame_errors_total()));
  // Every counter, dropped frames by kind included (a flood or a noisy bus shows here).
  std::fprintf(stderr, "[ctrl] link counters: %s\n", link::describe_counters(endpoint.counters()).c_str());
  std::fprintf(stderr, "[ctrl] transport counters: %s\n", link::describe_socketcan_counters(host->transport_counters()).c_str());
  print_timing(stderr, wall_us, sim_end_us > sim_start_us ? sim_end_us - sim_start_us : 0, st,
               port->stats(), service.timing());
  return code(port->broken() ? ExitStatus::PeerGone : ExitStatus::Ok);
}

}  // namespace rig::control
