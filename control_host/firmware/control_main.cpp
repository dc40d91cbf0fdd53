// The control host as firmware: the image a board of the robot runs (rig_control_host.elf).
// The same code as `control_host serve` on Linux — the executive with its fixed tick and
// deadline monitor, the link session, the action source, core memory, the link service
// between ticks — over the board's lines instead of sockets:
//   UART1  the CAN channel: slcan (link/slcan.hpp) to the host's slcand and kernel driver
//   UART2  the robot: the port wire's framed stream (hal/port_wire.hpp) to firmware_sim's
//          robot process, whose battery-backed RAM keeps the core memory (port_core_store)
//   UART0  the console: the event log ("[ctrl] ..." as on Linux) and one-letter commands
//          (l: a STATUS line; r: reset)
// It is told its node id, tick, start state and the planner's map by its configuration
// sector (control_config.hpp, written by `control_host mcu-config`).
//
// Lines it prints for the tools: BOOT, then CONFIG (a problem: it halts), ROBOT (waiting
// for the robot), "[ctrl] serving on ...", MEMORY once serving; STOPPED when the robot is
// gone (it then resets and waits for it again). Board-agnostic: board.hpp only.
#include <cstddef>
#include <cstdint>
#include <new>
#include <utility>

#include "control_host/board/board.hpp"
#include "control_host/core_image.hpp"
#include "control_host/executive.hpp"
#include "control_host/firmware/board_streams.hpp"
#include "control_host/firmware/console.hpp"
#include "control_host/firmware/control_config.hpp"
#include "control_host/firmware/port_core_store.hpp"
#include "control_host/link_action_source.hpp"
#include "control_host/link_service.hpp"
#include "control_host/stream_port.hpp"
#include "link/session.hpp"
#include "link/slcan_transport.hpp"
#include "util/text_line.hpp"

namespace {

using rig::firmware::console_line;
using rig::util::TextLine;
namespace control = rig::control;
namespace link = rig::link;

// [us] a robot that has not answered a round trip for this long is gone (its process
// ended or the line broke): the firmware stops, resets and waits for it again.
// Generous: under emulation inside a loaded VM a lockstep robot's answer has taken seconds.
constexpr std::uint64_t kRobotTimeout_us = 30'000'000;
// The camera frame: the datasheet camera's 64 x 48 (hal/camera_geometry.hpp), not
// LineVision's largest (kMaxFrameBytes = 19200 bytes would not fit the 32 KiB budget).
constexpr std::size_t kFrameBytes = 64 * 48;
alignas(4) std::uint8_t g_frame[kFrameBytes];
static_assert(kFrameBytes <= control::kMaxFrameBytes);

rig::firmware::CanSerial g_can_serial;
rig::firmware::RobotSerial g_robot_serial;
rig::firmware::ConsoleLog g_log;
control::CoreImage g_image;

// Everything with a constructor is placed in storage of its own, so the map file names each
// object and its size, and nothing runs before main.
template <class T>
struct Storage {
  alignas(T) std::byte bytes[sizeof(T)];
};
Storage<rig::firmware::ControlConfig> g_config_storage;
Storage<control::StreamHardwarePort> g_port_storage;
Storage<rig::firmware::PortCoreStore> g_core_storage;
Storage<link::SlcanTransport> g_slcan_storage;
Storage<link::LinkEndpoint> g_endpoint_storage;
Storage<control::LinkActionSource> g_source_storage;
Storage<control::Executive> g_executive_storage;
Storage<control::LinkService> g_service_storage;

void kick() { rig::board::watchdog_kick(); }

[[noreturn]] void halt(const TextLine& why) {
  console_line(why.view());
  for (;;) {  // nothing to do without it; the watchdog is kept quiet, the console answers
    kick();
    char c = 0;
    if (rig::board::console_read(&c, 1) == 1 && c == 'r') rig::board::system_reset();
    rig::board::wait_for_interrupt();
  }
}

// The robot port's waits: the link is served in those that end a tick (serve), every wait
// kicks the watchdog and sleeps to the next interrupt, and gives up after kRobotTimeout_us.
class RobotWait final : public control::StreamHardwarePort::Waiter {
 public:
  void begin() override { start_us_ = rig::board::now_us(); }
  void serve() override {
    if (service_) service_->serve_link_while_port_waits();
  }
  bool idle() override {
    kick();
    if (rig::board::now_us() - start_us_ > kRobotTimeout_us) return false;
    rig::board::wait_for_interrupt();
    return true;
  }
  void attach(control::LinkService& s) { service_ = &s; }

 private:
  std::uint64_t start_us_ = 0;
  control::LinkService* service_ = nullptr;
};
RobotWait g_robot_wait;

void print_status(const link::LinkEndpoint& endpoint, const control::Executive& exec,
                  const control::LinkActionSource& source);

// The CAN link over the slcan line, on the board's clock; the console is read here too.
class SlcanLinkDriver final : public control::LinkDriver {
 public:
  SlcanLinkDriver(link::SlcanTransport& transport, link::LinkEndpoint& endpoint) : transport_(transport), endpoint_(endpoint) {}
  void step(std::uint64_t max_wait_us) override {
    const std::uint64_t start = rig::board::now_us();
    for (;;) {
      bool got = false;
      link::CanFrame f;
      while (transport_.receive(f)) {
        endpoint_.on_frame(f, rig::board::now_us());
        got = true;
      }
      endpoint_.poll(rig::board::now_us());
      read_console();
      kick();
      if (got || rig::board::now_us() - start >= max_wait_us) return;
      rig::board::wait_for_interrupt();
    }
  }
  std::uint64_t now_us() override { return rig::board::now_us(); }
  bool stop_requested() override { return false; }  // a board runs until it loses power
  void show(const control::Executive& exec, const control::LinkActionSource& source) {
    exec_ = &exec;
    source_ = &source;
  }

 private:
  void read_console() {
    char c = 0;
    if (rig::board::console_read(&c, 1) != 1) return;
    if (c == 'l' && exec_) print_status(endpoint_, *exec_, *source_);
    if (c == 'r') rig::board::system_reset();
  }
  link::SlcanTransport& transport_;
  link::LinkEndpoint& endpoint_;
  const control::Executive* exec_ = nullptr;
  const control::LinkActionSource* source_ = nullptr;
};

[[gnu::noinline]] void print_status(const link::LinkEndpoint& endpoint, const control::Executive& exec,
                                    const control::LinkActionSource& source) {
  const auto& st = exec.stats();
  const link::LinkCounters& c = endpoint.counters();
  TextLine t;
  t.str("STATUS link=").str(link::link_state_name(endpoint.state())).key("epoch").unum(endpoint.local_epoch())
      .key("ticks").unum(st.ticks).key("overruns").unum(st.overruns).key("max_work_us").unum(st.max_work_us)
      .key("ok").unum(st.actions_ok).key("failed").unum(st.actions_failed)
      .key("assigns").unum(source.stats().assigns).key("reports").unum(source.stats().reports)
      .key("frames_sent").unum(c.frames_sent).key("retransmitted").unum(c.frames_retransmitted)
      .key("can_rx_stalls").unum(rig::board::can_serial_rx_stalls())
      .key("robot_rx_stalls").unum(rig::board::robot_serial_rx_stalls())
      .key("stack_peak").unum(rig::board::stack_peak_bytes());
  console_line(t.view());
}

[[gnu::noinline]] const rig::firmware::ControlConfig& read_config() {
  TextLine problem;
  auto parsed = rig::firmware::parse_control_config(rig::board::config_sector(), &problem);
  if (!parsed) halt(TextLine().str("CONFIG ").str(problem.view()));
  return *new (g_config_storage.bytes) rig::firmware::ControlConfig(std::move(*parsed));  // a copy would allocate
}

// Hello until the robot answers (it may start after the board).
[[gnu::noinline]] control::StreamHardwarePort& connect_robot() {
  for (;;) {
    auto* port = new (g_port_storage.bytes) control::StreamHardwarePort(g_robot_serial, g_robot_wait);
    std::uint32_t version = 0;
    if (port->connect(&version)) {
      const auto& cam = port->describe().camera;
      if (static_cast<std::size_t>(cam.width_px) * static_cast<std::size_t>(cam.height_px) > kFrameBytes)
        halt(TextLine().str("ROBOT camera ").num(cam.width_px).str("x").num(cam.height_px)
                 .str(" is larger than the firmware's frame buffer (64x48)"));
      return *port;
    }
    if (version != 0)
      halt(TextLine().str("ROBOT speaks port protocol version ").unum(version).str(", want ")
               .unum(control::kPortWireVersion));
    console_line("ROBOT no answer on the robot port: waiting");
  }
}

struct Node {
  link::SlcanTransport& transport;
  link::LinkEndpoint& endpoint;
  control::LinkActionSource& source;
  control::Executive& exec;
};

[[gnu::noinline]] Node start_node(const rig::firmware::ControlConfig& config, control::StreamHardwarePort& port,
                                  rig::firmware::PortCoreStore& core) {
  auto* transport = new (g_slcan_storage.bytes) link::SlcanTransport(g_can_serial);
  auto* source = new (g_source_storage.bytes) control::LinkActionSource(config.map, &g_log);
  link::LinkConfig lc;
  lc.role = link::Role::ControlHost;
  lc.control_host_node = config.node;
  lc.local_epoch = static_cast<std::uint16_t>(1 + core.boots() % 65535);  // new at every start
  auto* endpoint = new (g_endpoint_storage.bytes) link::LinkEndpoint(*transport, *source, lc);
  source->attach(*endpoint);
  source->attach_core(core, g_image);
  port.bind_frame_buffer(g_frame);
  control::ExecutiveConfig ec;
  ec.tick_hz = config.tick_hz;
  auto* exec = new (g_executive_storage.bytes) control::Executive(port, *source, g_frame, ec);
  if (!exec->ready()) halt(TextLine().str("CONFIG ").str(exec->config_error()));
  exec->set_present_state(config.start);
  return {*transport, *endpoint, *source, *exec};
}

[[gnu::noinline]] void resume(Node& n, control::StreamHardwarePort& port, const rig::firmware::PortCoreStore& core) {
  TextLine damage;
  const auto previous = core.previous(&damage);
  if (!damage.empty()) g_log.line(TextLine().str("[ctrl] core memory image damaged (").str(damage.view()).str("): starting afresh").view());
  if (!previous) return;
  const control::RestoreResult r = control::resume_from_core(*previous, n.source, n.exec, port);
  if (r == control::RestoreResult::Rejected) return;
  const rig::route::State s = n.exec.estimated_state();
  const char heading[2] = {rig::route::dir_letter(s.dir), 0};
  g_log.line(TextLine().str("[ctrl] resumed from core memory (").unum(previous->writes).str(" writes): estimate S(")
                 .num(s.x).str(",").num(s.y).str(",").str(heading).str(")")
                 .str(r == control::RestoreResult::ResumedInterrupted ? ", an action was running" : "").view());
}

[[gnu::noinline]] void print_serving(const rig::firmware::ControlConfig& config, const link::LinkEndpoint& endpoint) {
  const char heading[2] = {rig::route::dir_letter(config.start.dir), 0};
  g_log.line(TextLine().str("[ctrl] serving on slcan (node ").unum(config.node).str(", epoch ")
                 .unum(endpoint.local_epoch()).str("), robot on the robot port at S(").num(config.start.x).str(",")
                 .num(config.start.y).str(",").str(heading).str("), ").unum(config.tick_hz).str(" Hz, map ")
                 .num(config.map.width()).str("x").num(config.map.height()).view());
  TextLine t;
  t.str("MEMORY executive=").unum(sizeof(control::Executive)).key("endpoint").unum(sizeof(link::LinkEndpoint))
      .key("source").unum(sizeof(control::LinkActionSource)).key("slcan").unum(sizeof(link::SlcanTransport))
      .key("port").unum(sizeof(control::StreamHardwarePort)).key("core_store").unum(sizeof(rig::firmware::PortCoreStore))
      .key("frame").unum(sizeof g_frame).key("stack").unum(rig::board::stack_bytes())
      .key("watchdog_ms").unum(rig::board::watchdog_timeout_ms());
  console_line(t.view());
}

}  // namespace

int main() {
  rig::board::init();
  rig::firmware::print_boot_line();
  const rig::firmware::ControlConfig& config = read_config();
  control::StreamHardwarePort& port = connect_robot();
  auto* core = new (g_core_storage.bytes) rig::firmware::PortCoreStore(port);
  if (!core->start()) halt(TextLine().str("ROBOT port failed reading its battery-backed RAM"));
  Node node = start_node(config, port, *core);
  resume(node, port, *core);
  node.source.set_present_report(node.exec.present_report());
  node.endpoint.set_status(link::NodeStatus::Ready);
  print_serving(config, node.endpoint);

  SlcanLinkDriver driver(node.transport, node.endpoint);
  driver.show(node.exec, node.source);
  auto* service = new (g_service_storage.bytes)
      control::LinkService(driver, node.source, node.exec, port, core, g_image, &g_log);
  g_robot_wait.attach(*service);
  node.exec.run(~0ull, service);
  port.flush();
  print_status(node.endpoint, node.exec, node.source);
  console_line(TextLine().str("STOPPED the robot is gone (").str(port.last_failure())
                   .str("): resetting to wait for it").view());
  rig::board::system_reset();
}
