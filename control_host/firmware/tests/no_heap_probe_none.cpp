// The no-heap probes' skeleton: links (the guard is not tripped by the board alone).
#include "control_host/board/board.hpp"

int main() {
  rig::board::init();
  rig::board::console_write("probe\n", 6);
  for (;;) rig::board::wait_for_interrupt();
}
