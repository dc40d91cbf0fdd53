#include "control_host/firmware/console.hpp"

#include "control_host/board/board.hpp"
#include "util/text_line.hpp"

namespace rig::firmware {

void console_line(std::string_view line) {
  board::console_write(line.data(), line.size());
  board::console_write("\n", 1);
}

[[gnu::noinline]] void print_boot_line() {
  const board::ResetRecord& r = board::last_reset();
  util::TextLine t;
  t.str("BOOT board=").str(board::name()).key("reset").str(board::reset_cause_name(r.cause))
      .key("cfsr").hex(r.cfsr).key("hfsr").hex(r.hfsr).key("pc").hex(r.pc).key("lr").hex(r.lr)
      .key("exception").unum(r.irq).key("resets").unum(r.resets);
  console_line(t.view());
}

}  // namespace rig::firmware
