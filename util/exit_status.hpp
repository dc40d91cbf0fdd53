// exit_status: the exit statuses of the rig's commands, by name. A command returns one of
// these and documents the ones it uses in its --help (exit_status_footer), each with what
// it means for that command, so the same number means the same kind of end everywhere:
// tools/demo and the tests read them.
#pragma once

#include <initializer_list>
#include <string>
#include <utility>

namespace rig {

enum class ExitStatus : int {
  Ok = 0,           // done: the goal reached, the document written, stopped by a signal as asked
  BadInput = 1,     // a usage error, or an input (file, option value) refused
  Unreachable = 2,  // the goal cannot be reached on what is known; a command refused
  NotDone = 3,      // ended before its goal: a timeout, the operator quit, an action failed
  CanFailure = 4,   // the CAN interface could not be opened or used
  PeerGone = 5,     // the process at the other end went away (the robot, the arm; robots that left)
};

constexpr int code(ExitStatus s) { return static_cast<int>(s); }

// "Exit status: 0 goal reached, 1 bad input, ..." for cli::configure's footer, from the
// statuses a command uses and what each means there.
inline std::string exit_status_footer(std::initializer_list<std::pair<ExitStatus, const char*>> statuses) {
  std::string out = "Exit status:";
  const char* sep = " ";
  for (const auto& [status, meaning] : statuses) {
    out += sep + std::to_string(code(status)) + " " + meaning;
    sep = ", ";
  }
  return out + ".\n";
}

}  // namespace rig
