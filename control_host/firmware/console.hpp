// The firmware's console (board.hpp's UART0): its text lines and the BOOT line every image
// prints first — why the board last reset, from the reset record. Also a LogSink onto it,
// for the portable code's event log (the Linux control host's stderr).
#pragma once

#include <string_view>

#include "util/log_sink.hpp"

namespace rig::firmware {

void console_line(std::string_view line);
// "BOOT board=... reset=<cause> cfsr=... hfsr=... pc=... lr=... exception=... resets=N"
void print_boot_line();

class ConsoleLog final : public util::LogSink {
 public:
  void line(std::string_view text) override { console_line(text); }
};

}  // namespace rig::firmware
