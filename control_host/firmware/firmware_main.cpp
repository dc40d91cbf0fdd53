// The control-host firmware's main: boots the board, says why it last reset, runs the
// bench (the line vision cases and the executive on the synthetic robot, bench.hpp), prints
// its memory figures and DONE, then serves one-letter console commands (for the tests):
//   f  provoke a hard fault (the fault handler records it and resets)
//   w  hang without kicking the watchdog (it resets; the record says watchdog)
//   s  overflow the stack (it sits at the bottom of SRAM: the overflow faults, recorded)
//   r  request a reset
// Board-agnostic: the board is reached only through control_host/board/board.hpp.
#include <cstddef>
#include <cstdint>
#include <new>
#include <string_view>

#include "control_host/board/board.hpp"
#include "control_host/executive.hpp"
#include "control_host/firmware/bench.hpp"
#include "control_host/firmware/text_line.hpp"
#include "control_host/line_vision.hpp"

namespace {

using rig::firmware::TextLine;

// Everything big is here, in .bss, each under its own name in the map file.
// The camera frame: the bench camera's, not LineVision's largest (kMaxFrameBytes = 19200
// bytes would not fit the 32 KiB budget beside the rest, and the camera is 64 x 48).
alignas(4) std::uint8_t g_frame[rig::firmware::kBenchFrameBytes];
static_assert(sizeof g_frame <= rig::control::kMaxFrameBytes);
rig::firmware::ExecutiveBenchStorage g_executive_bench;  // the port, the source, the executive
// The vision cases' LineVision (the executive has its own inside), constructed in run by
// placement: a LineVision has non-zero defaults, so a plain global would sit in .data and
// cost its 2 KB twice, once in RAM and once in flash for the initial copy.
alignas(rig::control::LineVision) std::byte g_vision_storage[sizeof(rig::control::LineVision)];

void console_line(std::string_view line) {
  rig::board::console_write(line.data(), line.size());
  rig::board::console_write("\n", 1);
}

// The watchdog's margin: the longest time between two kicks during the bench.
std::uint64_t g_last_kick_us = 0;
std::uint64_t g_max_kick_gap_us = 0;

void kick() {
  const std::uint64_t now = rig::board::now_us();
  if (g_last_kick_us != 0 && now - g_last_kick_us > g_max_kick_gap_us) g_max_kick_gap_us = now - g_last_kick_us;
  g_last_kick_us = now;
  rig::board::watchdog_kick();
}

[[gnu::noinline]] void print_reset() {
  const rig::board::ResetRecord& r = rig::board::last_reset();
  TextLine t;
  t.str("BOOT board=").str(rig::board::name()).key("reset").str(rig::board::reset_cause_name(r.cause))
      .key("cfsr").hex(r.cfsr).key("hfsr").hex(r.hfsr).key("pc").hex(r.pc).key("lr").hex(r.lr)
      .key("exception").unum(r.irq).key("resets").unum(r.resets);
  console_line(t.view());
}

// Recursion without end (until the stack runs off SRAM): the 's' command.
[[gnu::noinline]] unsigned overflow_stack(unsigned depth) {
  volatile std::uint8_t pad[64];
  pad[0] = static_cast<std::uint8_t>(depth);
  return depth == 0 ? pad[0] : overflow_stack(depth + 1) + pad[0];
}

// Not inlined into main: their TextLines stay off main's frame during the bench.
[[gnu::noinline]] bool run_bench() {
  rig::firmware::BenchMemory memory{*new (g_vision_storage) rig::control::LineVision, g_frame};
  rig::firmware::run_vision_cases(memory, console_line, kick);
  rig::firmware::run_siphash_check(console_line);
  kick();
  return rig::firmware::run_executive(memory, g_executive_bench, kick, console_line, true);
}

[[gnu::noinline]] void print_memory(std::uint64_t bench_us) {
  TextLine t;
  t.str("MEMORY").key("executive").unum(sizeof(rig::control::Executive))
      .key("line_vision").unum(sizeof(rig::control::LineVision)).key("frame").unum(sizeof g_frame)
      .key("bench_port").unum(sizeof(rig::firmware::BenchPort))
      .key("list_source").unum(sizeof(rig::firmware::ListSource))
      .key("stack").unum(rig::board::stack_bytes()).key("stack_peak").unum(rig::board::stack_peak_bytes())
      .key("rx_dropped").unum(rig::board::console_rx_dropped())
      .key("watchdog_ms").unum(rig::board::watchdog_timeout_ms())
      .key("max_kick_gap_us").unum(g_max_kick_gap_us)
      .key("bench_us").unum(bench_us);
  console_line(t.view());
}

}  // namespace

int main() {
  rig::board::init();
  print_reset();
  const std::uint64_t t0 = rig::board::now_us();
  const bool ok = run_bench();
  print_memory(rig::board::now_us() - t0);
  console_line(ok ? "DONE ok" : "DONE failed");

  for (;;) {
    kick();
    char c = 0;
    if (rig::board::console_read(&c, 1) == 1) {
      if (c == 'f') rig::board::provoke_hard_fault();
      if (c == 'w') {
        console_line("HANG");
        for (;;) {}
      }
      if (c == 's' && overflow_stack(1) != 0) console_line("STACK survived");  // never printed
      if (c == 'r') rig::board::system_reset();
    }
    rig::board::wait_for_interrupt();
  }
}
