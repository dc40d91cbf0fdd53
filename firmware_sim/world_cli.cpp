// world: edits a running simulator's real world over its control socket (world_control.hpp).
#include <cstdio>
#include <cstring>
#include <string>

#include "firmware_sim/world_control.hpp"

namespace {

void usage(std::FILE* to) {
  std::fputs(
      "usage: world [--name NAME] [--timeout MS] COMMAND [ARGS...]\n"
      "  Sends one command to the simulator whose world socket is @NAME (default rig-world;\n"
      "  control_host run --world-socket NAME) and prints its reply.\n"
      "  COMMAND: block X Y | unblock X Y | vanish X Y | restore X Y | route X Y |\n"
      "           obstacle X Y SIDE_M | clear | status   (X Y are map cells)\n"
      "  exit status: 0 ok, 2 the simulator refused the command, 1 usage or no simulator\n",
      to);
}

}  // namespace

int main(int argc, char** argv) {
  std::string name = "rig-world";
  int timeout_ms = 1000;
  int i = 1;
  for (; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") { usage(stdout); return 0; }
    if ((a == "--name" || a == "--timeout") && i + 1 < argc) {
      if (a == "--name") name = argv[++i];
      else timeout_ms = std::atoi(argv[++i]);
      continue;
    }
    if (a.rfind("--", 0) == 0) {
      std::fprintf(stderr, "world: unknown or incomplete option '%s' (see --help)\n", a.c_str());
      return 1;
    }
    break;
  }
  if (i >= argc) {
    std::fputs("world: no command given (see --help)\n", stderr);
    return 1;
  }
  std::string command;
  for (; i < argc; ++i) command += (command.empty() ? "" : " ") + std::string(argv[i]);
  std::string error;
  const auto reply = rig::sim::world_request(name, command, timeout_ms > 0 ? timeout_ms : 1000, &error);
  if (!reply) {
    std::fprintf(stderr, "world: %s\n", error.c_str());
    return 1;
  }
  std::printf("%s\n", reply->c_str());
  return reply->rfind("ok", 0) == 0 ? 0 : 2;
}
