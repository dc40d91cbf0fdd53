// Must fail to link: uses operator new (libstdc++'s builds on malloc).
#include <memory>

#include "control_host/board/board.hpp"

int main() {
  rig::board::init();
  auto p = std::make_unique<int>(7);
  rig::board::console_write(reinterpret_cast<const char*>(p.get()), 1);
  for (;;) rig::board::wait_for_interrupt();
}
