// world: edits a running simulator's real world over its control socket (world_control.hpp).
#include <cstdio>
#include <string>
#include <vector>

#include "firmware_sim/world_control.hpp"
#include "util/cli.hpp"
#include "util/exit_status.hpp"

namespace {

const char* const kDescription =
    "usage: world [--name NAME] [--timeout MS] COMMAND [ARGS...]\n"
    "  Sends one command to the simulator whose world socket is @NAME (default rig-world;\n"
    "  control_host run --world-socket NAME) and prints its reply.\n"
    "  COMMAND: block X Y | unblock X Y | vanish X Y | restore X Y | route X Y |\n"
    "           obstacle X Y SIDE_M | clear | status   (X Y are map cells)\n";
const std::string kFooter = rig::exit_status_footer({{rig::ExitStatus::Ok, "ok"},
                                                     {rig::ExitStatus::Unreachable, "the simulator refused the command"},
                                                     {rig::ExitStatus::BadInput, "usage or no simulator"}});
constexpr int kBadUsage = rig::code(rig::ExitStatus::BadInput);
constexpr int kDefaultTimeout_ms = 1000;

}  // namespace

int main(int argc, char** argv) {
  std::string name = "rig-world";
  int timeout_ms = kDefaultTimeout_ms;
  CLI::App app{"", "world"};
  rig::cli::configure(app, kDescription, kFooter);
  app.add_option("--name", name, "the simulator's world socket (default rig-world)")->type_name("NAME");
  rig::cli::add_converted(app, "--timeout", timeout_ms, rig::cli::number_form<int>("MS", "milliseconds"),
                          "how long to wait for the reply [ms] (default 1000; <= 0: the default)");
  // Parsing stops at the first word that is no option: that word and all after it are the
  // command's (SIDE_M may be negative), in order.
  app.prefix_command();
  if (const auto status = rig::cli::parse(app, argc, argv, kBadUsage)) return *status;
  const std::vector<std::string> words = app.remaining();
  if (words.empty()) {
    std::fputs("world: no command given (see --help)\n", stderr);
    return kBadUsage;
  }
  if (words.front().starts_with("--")) {  // an option CLI11 did not know stopped its parse
    std::fprintf(stderr, "world: unknown option '%s' (see --help)\n", words.front().c_str());
    return kBadUsage;
  }
  std::string command;
  for (const auto& word : words) command += (command.empty() ? "" : " ") + word;
  std::string error;
  const auto reply =
      rig::sim::world_request(name, command, timeout_ms > 0 ? timeout_ms : kDefaultTimeout_ms, &error);
  if (!reply) {
    std::fprintf(stderr, "world: %s\n", error.c_str());
    return kBadUsage;
  }
  std::printf("%s\n", reply->c_str());
  return rig::code(reply->rfind("ok", 0) == 0 ? rig::ExitStatus::Ok : rig::ExitStatus::Unreachable);
}
