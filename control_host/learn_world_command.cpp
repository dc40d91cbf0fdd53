#include "control_host/learn_world_command.hpp"

#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

#include "control_host/experiment_server.hpp"
#include "control_host/remote_manipulator.hpp"
#include "link/describe.hpp"
#include "link/host_link.hpp"
#include "util/cli.hpp"
#include "util/exit_status.hpp"
#include "util/stop_signal.hpp"

namespace rig::control {

namespace {

const char* const kDescription =
    "usage: control_host learn-world --iface IFACE [--arm NAME] [--journal FILE] [options]\n"
    "\n"
    "Executes the planner's learning experiments (planning_host learn --link IFACE) on the\n"
    "arm process NAME (firmware_sim's arm --name NAME, which holds the true PDDL world):\n"
    "each numbered primitive once, its report with the facts the arm sees. With --journal\n"
    "a killed control host started again with the same FILE carries on. Either host may\n"
    "start first. Runs until SIGTERM or SIGINT.\n"
    "example: arm --domain planning_host/learn/domains/paper-blocks.pddl \\\n"
    "             --problem planning_host/learn/domains/fig4.pddl &\n"
    "         control_host learn-world --iface vcan0 --journal learn.journal\n";
const std::string kFooter = exit_status_footer({{ExitStatus::Ok, "stopped by a signal"}, {ExitStatus::BadInput, "bad input"},
                                                {ExitStatus::CanFailure, "CAN failure"}, {ExitStatus::PeerGone, "the arm went away"}});
constexpr int kBadInput = code(ExitStatus::BadInput);
constexpr std::uint64_t kStep_us = 20'000;  // [us] longest wait in the link loop per round

struct Options {
  std::string iface, arm = "rig", journal, auth_key_path;
  int node = 1;
  bool quiet = false;
};

void add_options(CLI::App& app, Options& o) {
  cli::configure(app, kDescription, kFooter);
  app.add_option("--iface", o.iface, "SocketCAN interface (vcan0, vxcan1, can0)")->type_name("IFACE")->required();
  cli::add_converted(app, "--node", o.node,
                     cli::number_form<int>("N", "1..15", [](int n) { return n >= 1 && n <= link::kMaxNodeId; }),
                     "this control host's node id, 1..15 (default 1)");
  app.add_option("--arm", o.arm, "the arm process's socket @rig-arm-NAME (default rig)")->type_name("NAME");
  app.add_option("--journal", o.journal,
                 "the last primitive performed and its outcome, rewritten after each one;\n"
                 "started again with the same FILE after being killed, the host carries on")
      ->type_name("FILE");
  app.add_option("--auth-key-file", o.auth_key_path, "authenticate every link frame with this key (as serve)")
      ->type_name("FILE");
  app.add_flag("--quiet", o.quiet, "no event log on stderr");
}

}  // namespace

int run_learn_world_command(const std::vector<std::string>& args) {
  Options o;
  CLI::App app{"", "control_host learn-world"};
  add_options(app, o);
  if (const auto status = cli::parse(app, args, kBadInput)) return *status;
  std::optional<link::HostAuth> auth;
  if (auto err = link::prepare_host_auth(o.auth_key_path, link::Role::ControlHost, static_cast<std::uint8_t>(o.node), auth)) {
    std::cerr << "control_host learn-world: " << *err << "\n";
    return kBadInput;
  }
  std::string error;
  auto arm = RemoteManipulator::connect(o.arm, 10'000, &error);
  if (!arm) {
    std::cerr << "control_host learn-world: " << error << "\n";
    return code(ExitStatus::PeerGone);
  }
  std::FILE* log = o.quiet ? nullptr : stderr;
  ExperimentServer server(*arm, log);
  if (!o.journal.empty()) {
    if (auto err = server.open_journal(o.journal)) {
      std::cerr << "control_host learn-world: --journal " << *err << "\n";
      return kBadInput;
    }
  }
  auto host = std::make_unique<link::HostLink>(o.iface, link::Role::ControlHost, static_cast<std::uint8_t>(o.node), server, auth);
  if (!host->ok()) {
    std::cerr << "control_host learn-world: " << host->error() << "\n";
    return code(ExitStatus::CanFailure);
  }
  server.attach(host->endpoint(), link::monotonic_now_us);
  util::catch_stop_signals();
  if (log)
    std::fprintf(log, "[ctrl] learn-world on %s (node %d, epoch %u), arm %s, %s primitive %u\n", o.iface.c_str(), o.node,
                 host->epoch(), o.arm.c_str(), server.resumed() ? "resumed from the journal after" : "last",
                 server.last_primitive());
  while (!util::stop_requested() && !arm->broken()) {
    host->loop().step(kStep_us);
    server.poll();
  }
  std::fprintf(stderr,
               "[ctrl] learn-world stopped: last primitive %u; %d performed, %d answered from memory, %d recovered "
               "from the arm, %d stale ignored, %d rejected; link %s\n",
               server.last_primitive(), server.performed(), server.repeats_answered(), server.recovered_from_arm(),
               server.stale_ignored(), server.rejected(), link::describe_counters(host->endpoint().counters()).c_str());
  return code(arm->broken() ? ExitStatus::PeerGone : ExitStatus::Ok);
}

}  // namespace rig::control
