// control_host_run: `control_host run` (sim_harness/run_command.hpp), the executive on the
// in-process simulated robot. A binary of its own so that control_host links none of the
// simulator; `control_host run ARGS` executes `control_host_run ARGS`, and this binary
// names itself "control_host run" in its help and errors.
#include <string>
#include <vector>

#include "sim_harness/run_command.hpp"

int main(int argc, char** argv) {
  return rig::control::run_command(std::vector<std::string>(argv + (argc > 0 ? 1 : 0), argv + argc));
}
