// The control-host firmware's main: boots the board, says why it last reset, runs the
// bench (the line vision cases and the executive on the synthetic robot, bench.hpp), prints
// its memory figures and DONE, then is a node on the CAN channel — the link session over
// the slcan line (UART1; link_check.hpp until the action source is ported) — and serves
// one-letter console commands (for the tests):
//   l  print the link's figures (a LINK line)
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
#include "control_host/firmware/board_streams.hpp"
#include "control_host/firmware/console.hpp"
#include "control_host/firmware/bench.hpp"
#include "control_host/firmware/link_check.hpp"
#include "util/text_line.hpp"
#include "control_host/line_vision.hpp"
#include "link/session.hpp"
#include "link/slcan_transport.hpp"

namespace {

using rig::util::TextLine;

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

// The CAN channel: the slcan line on the board's CAN serial port, the session's endpoint
// (about 13 KB: its windows and large-message buffers; constructed in place, so the map
// names it) and the link check application.
rig::firmware::CanSerial g_can_serial;
alignas(rig::link::SlcanTransport) std::byte g_slcan_storage[sizeof(rig::link::SlcanTransport)];
alignas(rig::link::LinkEndpoint) std::byte g_endpoint_storage[sizeof(rig::link::LinkEndpoint)];
alignas(rig::firmware::LinkCheck) std::byte g_link_check_storage[sizeof(rig::firmware::LinkCheck)];

using rig::firmware::console_line;

// The watchdog's margin: the longest time between two kicks during the bench.
std::uint64_t g_last_kick_us = 0;
std::uint64_t g_max_kick_gap_us = 0;

void kick() {
  const std::uint64_t now = rig::board::now_us();
  if (g_last_kick_us != 0 && now - g_last_kick_us > g_max_kick_gap_us) g_max_kick_gap_us = now - g_last_kick_us;
  g_last_kick_us = now;
  rig::board::watchdog_kick();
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
      .key("rx_stalls").unum(rig::board::console_rx_stalls())
      .key("watchdog_ms").unum(rig::board::watchdog_timeout_ms())
      .key("max_kick_gap_us").unum(g_max_kick_gap_us)
      .key("bench_us").unum(bench_us);
  console_line(t.view());
}

struct LinkNode {
  rig::link::SlcanTransport& transport;
  rig::link::LinkEndpoint& endpoint;
  rig::firmware::LinkCheck& app;
};

// The session's epoch: it must differ on every restart. The reset count does across resets;
// a power cycle starts it again (core memory in flash will keep a boot counter: issue 27).
[[gnu::noinline]] LinkNode start_link() {
  auto* transport = new (g_slcan_storage) rig::link::SlcanTransport(g_can_serial);
  auto* app = new (g_link_check_storage) rig::firmware::LinkCheck;
  rig::link::LinkConfig config;
  config.role = rig::link::Role::ControlHost;
  config.control_host_node = 1;
  config.local_epoch = static_cast<std::uint16_t>(1 + rig::board::last_reset().resets % 65535);
  auto* endpoint = new (g_endpoint_storage) rig::link::LinkEndpoint(*transport, *app, config);
  app->attach(*endpoint);
  endpoint->set_status(rig::link::NodeStatus::Ready);
  return {*transport, *endpoint, *app};
}

void service_link(LinkNode& n) {
  const std::uint64_t now = rig::board::now_us();
  rig::link::CanFrame f;
  while (n.transport.receive(f)) n.endpoint.on_frame(f, now);
  n.app.pump(now);
  n.endpoint.poll(now);
}

[[gnu::noinline]] void print_link(const LinkNode& n) {
  const rig::link::LinkCounters& c = n.endpoint.counters();
  const rig::firmware::LinkCheckStats& a = n.app.stats();
  const rig::link::SlcanCounters& s = n.transport.adapter().counters();
  TextLine t;
  t.str("LINK state=").str(rig::link::link_state_name(n.endpoint.state()))
      .key("epoch").unum(n.endpoint.local_epoch()).key("peer_epoch").unum(n.endpoint.peer_epoch())
      .key("frames_sent").unum(c.frames_sent).key("frames_received").unum(c.frames_received)
      .key("retransmitted").unum(c.frames_retransmitted)
      .key("link_ups").unum(a.link_ups).key("assigns").unum(a.assigns).key("out_of_order").unum(a.out_of_order)
      .key("last_id").unum(n.app.last_id()).key("reports").unum(a.reports).key("requests").unum(a.requests)
      .key("slcan_lines").unum(s.lines).key("slcan_refused").unum(s.refused)
      .key("slcan_open").unum(n.transport.adapter().open() ? 1 : 0)
      .key("bitrate_index").num(n.transport.adapter().bitrate_index())
      .key("rx_stalls").unum(rig::board::can_serial_rx_stalls())
      .key("stack_peak").unum(rig::board::stack_peak_bytes())
      .key("endpoint_bytes").unum(sizeof(rig::link::LinkEndpoint));
  console_line(t.view());
}

}  // namespace

int main() {
  rig::board::init();
  rig::firmware::print_boot_line();
  const std::uint64_t t0 = rig::board::now_us();
  const bool ok = run_bench();
  print_memory(rig::board::now_us() - t0);
  console_line(ok ? "DONE ok" : "DONE failed");

  LinkNode link = start_link();
  for (;;) {
    kick();
    service_link(link);
    char c = 0;
    if (rig::board::console_read(&c, 1) == 1) {
      if (c == 'l') print_link(link);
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
