// Must fail to link: calls malloc (the board's no-heap guard, no_heap.cpp).
#include <cstdlib>

#include "control_host/board/board.hpp"

int main() {
  rig::board::init();
  void* volatile p = std::malloc(16);
  rig::board::console_write(static_cast<const char*>(p), 1);
  for (;;) rig::board::wait_for_interrupt();
}
