// The firmware control host's CAN path (issue 27, PROTOCOL.md §16) through the real driver:
// this process plays the slcan adapter on the master side of a pty (link/slcan_transport),
// can-utils' slcand attaches the kernel's slcan line discipline to the slave side, and the
// kernel makes it the SocketCAN interface slcanrig. Then the §3.1 run: the planning host's
// PlannerLinkServer on SocketCAN (slcanrig) against the control host's LinkActionSource on
// the adapter's side — the planner's code unchanged, its frames through the kernel driver.
// Needs root, the slcan module and can-utils: label can (tools/canvm loads the module).
// Every wait is keyed to a state (the interface exists, the link is up, the goal), capped.
#include <gtest/gtest.h>

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <set>
#include <string>

#include "control_host/link_action_source.hpp"
#include "link/endpoint_loop.hpp"
#include "link/serial_stream.hpp"
#include "link/session.hpp"
#include "link/slcan_transport.hpp"
#include "link/socketcan_transport.hpp"
#include "planning_host/link_server.hpp"
#include "planning_host/sim_executor.hpp"
#include "tests/can_test_support.hpp"
#include "tests/instant_executive.hpp"

namespace rig {
namespace {

constexpr const char* kIface = "slcanrig";
constexpr std::uint64_t kCap_us = 120'000'000;  // [us] the longest a run here may take
constexpr std::uint64_t kUpCap_us = 20'000'000;  // [us] ... and bringing the interface up

// The adapter on a pty, made an interface by slcand (-o open, -s6 500 kbit/s, -F in the
// foreground so that this process owns it and stops it).
class SlcanInterface {
 public:
  SlcanInterface() : pty_(link::open_pty()) {
    if (!pty_.error.empty()) return;
    stream_ = std::make_unique<link::SerialStream>(pty_.master_fd);
    transport_ = std::make_unique<link::SlcanTransport>(*stream_);
    slcand_ = std::make_unique<test::Slcand>(pty_.slave_path, kIface);
  }
  // Serves the line until the interface exists and the adapter is open, then brings the
  // interface up. False (and why) when that does not happen within the cap.
  bool bring_up(std::string& why) {
    if (!pty_.error.empty()) return why = pty_.error, false;
    const std::uint64_t end = link::monotonic_now_us() + kUpCap_us;
    while (!(slcand_->interface_exists() && transport_->adapter().open())) {
      if (link::monotonic_now_us() > end) {
        why = std::string(slcand_->interface_exists() ? "" : "no ") + kIface + ", adapter " +
              (transport_->adapter().open() ? "open" : "closed") + " after " +
              std::to_string(transport_->adapter().counters().lines) + " lines";
        return false;
      }
      if (!slcand_->running()) return why = "slcand exited", false;
      serve(10);
      link::CanFrame f;
      while (transport_->receive(f)) {}  // takes the commands (no frame before the interface is up)
    }
    if (test::sh(std::string("ip link set ") + kIface + " up") != 0) return why = "ip link set up failed", false;
    return true;
  }
  // Waits up to wait_ms for bytes from the host; the frames go to receive().
  void serve(int wait_ms) {
    pollfd p{stream_->fd(), POLLIN, 0};
    ::poll(&p, 1, wait_ms);
  }
  link::SlcanTransport& transport() { return *transport_; }
  const link::SerialStream& stream() const { return *stream_; }

 private:
  link::PtyPair pty_;
  std::unique_ptr<link::SerialStream> stream_;
  std::unique_ptr<link::SlcanTransport> transport_;
  std::unique_ptr<test::Slcand> slcand_;
};

link::CanFrame frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  link::CanFrame f;
  f.id = id;
  for (std::uint8_t b : bytes) f.data[f.len++] = b;
  return f;
}

TEST(SlcanKernel, TheAdapterIsAnInterfaceBothWays) {
  RIG_REQUIRE_CAN("vcan0");
  SlcanInterface slcan;
  std::string why;
  ASSERT_TRUE(slcan.bring_up(why)) << why;
  EXPECT_EQ(slcan.transport().adapter().bitrate_index(), 6);  // slcand -s6
  link::SocketCanTransport host(kIface);
  ASSERT_TRUE(host.is_open()) << host.open_error();

  // Host -> adapter: a frame sent on the interface reaches this side as a frame.
  ASSERT_EQ(host.send(frame(0x123, {0xDE, 0xAD, 0xBE, 0xEF})), link::SendResult::Sent);
  link::CanFrame got;
  const std::uint64_t end = link::monotonic_now_us() + kCap_us;
  while (!slcan.transport().receive(got) && link::monotonic_now_us() < end) slcan.serve(10);
  EXPECT_EQ(got.id, 0x123u);
  ASSERT_EQ(got.len, 4);
  EXPECT_EQ(got.data[3], 0xEF);

  // Adapter -> host: a frame this side sends comes out of the interface.
  ASSERT_EQ(slcan.transport().send(frame(0x2A5, {1, 2, 3, 4, 5, 6, 7, 8})), link::SendResult::Sent);
  bool seen = false;
  while (!seen && link::monotonic_now_us() < end) {
    link::CanFrame f;
    while (host.receive(f))
      if (f.id == 0x2A5 && f.len == 8 && f.data[7] == 8) seen = true;
    slcan.serve(10);
  }
  EXPECT_TRUE(seen);
  EXPECT_TRUE(slcan.stream().error().empty()) << slcan.stream().error();
}

struct Section31 {
  bool goal = false;
  std::size_t failures = 0, reports = 0;
  std::vector<std::uint16_t> executed;
  std::uint64_t ctrl_frames = 0, plan_frames = 0;
  std::uint64_t plan_retransmitted = 0;  // the planner's frames sent again (netem's losses)
};

// §3.1 with (7,9) blocked; `netem` (if not empty) on the interface's egress: the planner's
// frames to the adapter.
Section31 run_section31(const std::string& netem) {
  Section31 out;
  SlcanInterface slcan;
  std::string why;
  EXPECT_TRUE(slcan.bring_up(why)) << why;
  if (!why.empty()) return out;
  if (!netem.empty()) {
    EXPECT_EQ(test::sh(std::string("tc qdisc add dev ") + kIface + " root netem " + netem), 0);
  }
  auto r = route::RouteMap::load(std::string(RIG_MAPS_DIR) + "/etl1975.map");
  const route::RouteMap map = std::get<route::RouteMap>(std::move(r));
  const route::State from{3, 3, route::Dir::S}, to{15, 9, route::Dir::E};

  planning::SimExecutor world(map, {{7, 9}}, from);
  control::LinkActionSource source(map, nullptr);
  link::LinkConfig cc;
  cc.role = link::Role::ControlHost;
  cc.local_epoch = 7;
  link::LinkEndpoint ctrl(slcan.transport(), source, cc);
  source.attach(ctrl);
  test_support::InstantExecutive exec(source, world);

  link::SocketCanTransport plan_port(kIface);
  EXPECT_TRUE(plan_port.is_open()) << plan_port.open_error();
  planning::Planner planner(map, planning::HistoryMap{}, planning::PlannerConfig{}, [] { return std::string("t"); });
  planning::PlannerLinkServer server(planner, nullptr, nullptr);
  EXPECT_FALSE(server.begin(from, to, {}));
  link::LinkConfig pc;
  pc.role = link::Role::Planner;
  pc.local_epoch = 100;
  pc.rto_initial_us = link::kHostRtoInitial_us;
  link::LinkEndpoint plan(plan_port, server, pc);
  server.attach(plan);

  const std::uint64_t start = link::monotonic_now_us();
  std::uint64_t next_step = start;
  for (std::uint64_t now = start; now < start + kCap_us; now = link::monotonic_now_us()) {
    link::CanFrame f;
    while (plan_port.receive(f)) plan.on_frame(f, now);
    while (slcan.transport().receive(f)) ctrl.on_frame(f, now);
    server.pump(now);
    source.pump(now);
    plan.poll(now);
    ctrl.poll(now);
    if (now >= next_step) {  // a 50 Hz executive
      exec.step();
      next_step = now + 20'000;
    }
    if (server.finished()) break;
    slcan.serve(1);
  }
  out.goal = server.finished() && planner.status() == planning::PlannerStatus::AtGoal;
  for (const auto& e : planner.trace())
    if (e.type == planning::TraceType::Exec) {
      ++out.reports;
      if (!e.ok) ++out.failures;
    }
  out.executed = exec.executed;
  out.ctrl_frames = ctrl.counters().frames_sent;
  out.plan_frames = plan.counters().frames_sent;
  out.plan_retransmitted = plan.counters().frames_retransmitted;
  EXPECT_EQ(world.robot(), to);
  EXPECT_TRUE(slcan.stream().error().empty()) << slcan.stream().error();
  EXPECT_EQ(slcan.transport().counters().unformattable, 0u);
  return out;
}

void expect_each_once_in_order(const Section31& o) {
  EXPECT_EQ(o.executed.size(), o.reports) << "a report for each action run";
  const std::set<std::uint16_t> seen(o.executed.begin(), o.executed.end());
  EXPECT_EQ(seen.size(), o.executed.size()) << "an action ran twice";
  EXPECT_TRUE(std::is_sorted(o.executed.begin(), o.executed.end()));
}

TEST(SlcanKernel, Section31ReachesTheGoalThroughTheKernelsSlcanDriver) {
  RIG_REQUIRE_CAN("vcan0");
  const Section31 o = run_section31("");
  EXPECT_TRUE(o.goal);
  EXPECT_EQ(o.failures, 1u);  // the go-ahead into (7,9)
  expect_each_once_in_order(o);
  EXPECT_GT(o.ctrl_frames, 0u);
  EXPECT_GT(o.plan_frames, 0u);
}

TEST(SlcanKernel, Section31ReachesTheGoalWithTheDriversFramesLostAndDelayed) {
  RIG_REQUIRE_CAN("vcan0");
  const Section31 o = run_section31("loss 10% delay 5ms 3ms");
  EXPECT_TRUE(o.goal);
  EXPECT_GT(o.plan_retransmitted, 0u) << "netem lost none of " << o.plan_frames << " frames";
  EXPECT_EQ(o.failures, 1u);
  expect_each_once_in_order(o);
}

}  // namespace
}  // namespace rig
