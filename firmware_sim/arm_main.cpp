// arm: the manipulator of a learning run (issue 11) as its own process, holding the true
// world (ManipulatorWorld over a PDDL domain with its preconditions) and serving it to the
// control host over arm_wire (hal/arm_wire.hpp). It outlives a killed control host; what
// it did is in its memory and, with --log, in a file.
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <chrono>
#include <filesystem>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "firmware_sim/manipulator_world.hpp"
#include "hal/arm_wire.hpp"
#include "util/cli.hpp"
#include "util/exit_status.hpp"
#include "util/stop_signal.hpp"

namespace {

const char* const kDescription =
    "usage: arm --domain D.pddl --problem P.pddl [--name NAME] [--log FILE]\n"
    "           [--hold-at N --hold-dir DIR]...\n"
    "  The arm of a learning run: the true world of the PDDL domain D (with its\n"
    "  preconditions) over problem P, served to `control_host learn-world --arm NAME`\n"
    "  on the abstract socket @rig-arm-NAME. Each primitive is performed once, by number.\n"
    "  example: arm --domain planning_host/learn/domains/gripper.pddl \\\n"
    "               --problem planning_host/learn/domains/gripper-p1.pddl --name rig\n";
const std::string kFooter = rig::exit_status_footer(
    {{rig::ExitStatus::Ok, "stopped by SIGTERM/SIGINT"}, {rig::ExitStatus::BadInput, "bad input or the socket is taken"}});

int fail(const std::string& what) {
  std::fprintf(stderr, "arm: %s\n", what.c_str());
  return rig::code(rig::ExitStatus::BadInput);
}

// Holds for tests and demos, keyed to a protocol event: after performing primitive N the
// arm says "hold N" on stderr and answers only once DIR/release-arm-N exists — so a host
// can be killed at exactly that moment (the arm has acted, no report has gone out).
struct Holds {
  std::set<std::uint32_t> at;
  std::string dir;
  void wait(std::uint32_t primitive) const {
    if (!at.count(primitive)) return;
    std::fprintf(stderr, "[arm] hold %u\n", primitive);
    const std::filesystem::path release = std::filesystem::path(dir) / ("release-arm-" + std::to_string(primitive));
    while (!rig::util::stop_requested() && !std::filesystem::exists(release)) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    std::fprintf(stderr, "[arm] released %u\n", primitive);
  }
};

// One connection's requests until it closes (or a signal).
void serve_client(int fd, rig::sim::ManipulatorWorld& arm, const Holds& holds) {
  static rig::control::ArmRequest request;
  static rig::control::ArmReply reply;
  while (!rig::util::stop_requested()) {
    const ssize_t n = ::recv(fd, &request, sizeof request, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    const std::size_t before = arm.application_log().size();
    const std::size_t out = rig::control::serve_arm_request(arm, request, static_cast<std::size_t>(n), reply);
    if (arm.application_log().size() > before) holds.wait(arm.application_log().back().primitive);
    if (::send(fd, &reply, out, MSG_NOSIGNAL) < 0) return;
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string domain_path, problem_path, name = "rig", log_path;
  CLI::App app{"", "arm"};
  rig::cli::configure(app, kDescription, kFooter);
  app.add_option("--domain", domain_path, "the true PDDL domain (with preconditions)")->type_name("D.pddl")->required();
  app.add_option("--problem", problem_path, "the PDDL problem: objects and initial state")->type_name("P.pddl")->required();
  app.add_option("--name", name, "the arm's socket @rig-arm-NAME (default rig)")->type_name("NAME");
  app.add_option("--log", log_path, "append every primitive performed as \"N applied|refused ACTION\"")->type_name("FILE");
  Holds holds;
  std::vector<std::uint32_t> hold_at;
  app.add_option("--hold-at", hold_at, "after performing primitive N, wait for DIR/release-arm-N before answering")
      ->type_name("N");
  app.add_option("--hold-dir", holds.dir, "where --hold-at looks for its release files")->type_name("DIR");
  if (const auto status = rig::cli::parse(app, argc, argv, 1)) return *status;
  holds.at.insert(hold_at.begin(), hold_at.end());
  if (!holds.at.empty() && holds.dir.empty()) return fail("--hold-at needs --hold-dir");
  auto d = rig::pddl::load_domain(domain_path);
  if (auto* e = std::get_if<rig::pddl::ParseError>(&d)) return fail(e->to_string());
  const auto& domain = std::get<rig::pddl::Domain>(d);
  auto p = rig::pddl::load_problem(problem_path, domain);
  if (auto* e = std::get_if<rig::pddl::ParseError>(&p)) return fail(e->to_string());
  const auto& problem = std::get<rig::pddl::Problem>(p);
  if (rig::strips::Task::ground_atom_count(domain, problem) > rig::strips::kMaxAtoms)
    return fail(problem_path + ": more than " + std::to_string(rig::strips::kMaxAtoms) + " ground atoms");
  rig::sim::ManipulatorWorld world(domain, problem, log_path);
  if (!world.log_ok()) return fail("--log " + world.log_error());

  sockaddr_un sa{};
  const socklen_t len = rig::control::arm_socket_address(name, sa);
  if (len == 0) return fail("--name '" + name + "' is too long");
  const int listen_fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
  if (listen_fd < 0) return fail(std::string("socket: ") + std::strerror(errno));
  if (::bind(listen_fd, reinterpret_cast<sockaddr*>(&sa), len) != 0 || ::listen(listen_fd, 2) != 0)
    return fail("cannot serve arm '" + name + "': " + std::strerror(errno) +
                (errno == EADDRINUSE ? " (another arm of that name runs)" : ""));
  // A signal ends a blocking accept or recv.
  rig::util::catch_stop_signals(rig::util::BlockingCalls::Interrupt);
  std::fprintf(stderr, "[arm] serving @rig-arm-%s: %d ground actions, %d atoms\n", name.c_str(),
               static_cast<int>(world.task().actions().size()), world.task().atom_count());
  while (!rig::util::stop_requested()) {
    const int fd = ::accept4(listen_fd, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0) {
      if (errno == EINTR) continue;
      return fail(std::string("accept: ") + std::strerror(errno));
    }
    serve_client(fd, world, holds);
    ::close(fd);
  }
  ::close(listen_fd);
  std::fprintf(stderr, "[arm] stopped: %zu primitives performed, %d answered again from memory, %d refused\n",
               world.application_log().size(), world.repeats(), world.refused());
  return rig::code(rig::ExitStatus::Ok);
}
