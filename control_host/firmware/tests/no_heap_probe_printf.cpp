// Must fail to link: printf of a double (newlib's stdio allocates its stream buffer, and
// its conversion of a double allocates too).
#include <cstdio>

#include "control_host/board/board.hpp"

int main(int argc, char**) {
  rig::board::init();
  std::printf("%f\n", 1.0 / argc);
  for (;;) rig::board::wait_for_interrupt();
}
