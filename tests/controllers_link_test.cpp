// The link on real CAN controller drivers (label controllers): two SJA1000 controllers on
// one bus (tools/canvm --controllers 2: QEMU's Kvaser PCIcan boards under the kernel's
// sja1000 + kvaser_pci drivers; on hardware, two adapters named can0 and can1 on one
// cable), each end of a session on its own controller. What vcan skips and a driver does:
// a transmit queue of 10 frames that refuses the 11th with ENOBUFS, a receive side that
// drops when its reader is slow, a controller that goes down and up (a cable pulled and
// plugged back in). Every accepted message must arrive exactly once, in order.
//
// QEMU's emulated bus has no bit timing, so each controller's qdisc here is what
// `tools/canbus up --controllers` makes in the VM: netem "rate B limit 10" (frames leave at
// the bit rate; the 11th queued one gets ENOBUFS). Without it the emulated SJA1000 sends
// 20,000 frames back to back and never fills its queue (measured).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "link/messages.hpp"
#include "link/session.hpp"
#include "tests/can_test_support.hpp"

namespace rig::link {
namespace {

constexpr std::uint8_t kNode = 5;
constexpr int kBitrate = 500000;  // [bit/s]

struct Collector final : LinkListener {
  std::vector<AppMessage> messages;
  std::vector<std::vector<std::uint8_t>> large;
  void on_message(const AppMessage& m) override { messages.push_back(m); }
  void on_large_message(LargeKind, std::span<const std::uint8_t> b) override {
    large.emplace_back(b.begin(), b.end());
  }
  void on_link_event(const LinkEvent&) override {}
};

// Both controllers configured as a rig bus: bitrate, restart-ms, qlen 10, bus time.
class Controllers : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const char* dev : {"can0", "can1"}) {
      if (test::sh(std::string("ip link show ") + dev + " >/dev/null 2>&1") != 0)
        FAIL() << "no CAN controller " << dev
               << ": this `controllers` test runs in tools/canvm --controllers 2 (or on two real adapters)";
      const std::string d = dev;
      ASSERT_EQ(test::sh("ip link set " + d + " down && ip link set " + d + " type can bitrate " +
                         std::to_string(kBitrate) + " restart-ms 100 && ip link set " + d +
                         " txqueuelen 10 up"),
                0);
      ASSERT_EQ(test::sh("tc qdisc replace dev " + d + " root netem rate " + std::to_string(kBitrate) +
                         "bit limit 10"),
                0);
    }
  }
  void TearDown() override {
    for (const char* dev : {"can0", "can1"}) {
      test::sh(std::string("tc qdisc del dev ") + dev + " root 2>/dev/null");
      test::sh(std::string("ip link set ") + dev + " up 2>/dev/null");
    }
  }
};

// A planner on can0 and a control host on can1, their sessions up.
struct Pair {
  explicit Pair(int host_receive_buffer_bytes = 0)
      : planner_can(SocketCanOptions{.interface = "can0", .filters = {to_id_filter(kPlannerRxFilter)}}),
        host_can(SocketCanOptions{.interface = "can1",
                                  .filters = {to_id_filter(control_host_rx_filter(kNode))},
                                  .receive_buffer_bytes = host_receive_buffer_bytes}),
        planner(planner_can, planner_rx, config(Role::Planner, 700)),
        host(host_can, host_rx, config(Role::ControlHost, 800)) {
    loop.add(planner, planner_can);
    loop.add(host, host_can);
  }
  static LinkConfig config(Role role, std::uint16_t epoch) {
    return LinkConfig{.role = role, .control_host_node = kNode, .local_epoch = epoch,
                      .link_timeout_us = 5'000'000};
  }
  bool up() {
    return loop.run_until([&] { return planner.is_up() && host.is_up(); }, 30'000'000);
  }
  SocketCanTransport planner_can, host_can;
  Collector planner_rx, host_rx;
  LinkEndpoint planner, host;
  EndpointLoop loop;
};

ActionAssignMsg assign(std::size_t i) {
  return ActionAssignMsg{.action_id = static_cast<ActionId>(i), .action = route::Action::GoAhead,
                         .state = {static_cast<int>(i % 16), 2, route::Dir::E}};
}

std::vector<std::uint8_t> pattern(std::size_t n, unsigned salt) {
  std::vector<std::uint8_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<std::uint8_t>(i * 7 + salt);
  return v;
}

// Sends `actions` assigns and `larges` large messages as fast as the planner's session
// takes them, pumping until all arrived; `during(delivered)` runs between steps.
template <class During>
bool send_all(Pair& p, std::size_t actions, const std::vector<std::vector<std::uint8_t>>& larges,
              std::vector<AppMessage>& sent, During&& during) {
  std::size_t large_next = 0;
  return p.loop.run_until(
      [&] {
        const std::uint64_t now = monotonic_now_us();
        if (large_next < larges.size() &&
            p.planner.send_large(LargeKind::PlanUpdate, larges[large_next], now) == SendStatus::Accepted)
          ++large_next;
        while (sent.size() < actions && p.planner.send(assign(sent.size()), now) == SendStatus::Accepted)
          sent.push_back(assign(sent.size()));
        during(p.host_rx.messages.size());
        return p.host_rx.messages.size() >= actions && p.host_rx.large.size() >= larges.size();
      },
      240'000'000);
}

TEST_F(Controllers, FullTransmitQueueEnobufsLosesNoAcceptedMessage) {
  Pair p;
  ASSERT_TRUE(p.up());
  const std::vector<std::vector<std::uint8_t>> larges = {pattern(4096, 1), pattern(2000, 2)};
  std::vector<AppMessage> sent;
  ASSERT_TRUE(send_all(p, 200, larges, sent, [](std::size_t) {}))
      << p.host_rx.messages.size() << " of 200 delivered, " << p.host_rx.large.size() << " of 2 large";
  EXPECT_GT(p.planner_can.counters().send_would_block, 0u) << "the 10-frame queue never filled";
  EXPECT_EQ(p.host_rx.messages, sent);  // each once, in order
  EXPECT_EQ(p.host_rx.large, larges);
  EXPECT_EQ(p.host.counters().messages_delivered, 200u);
  std::printf("can0: ENOBUFS answers %llu, frames sent %llu, retransmitted %llu\n",
              static_cast<unsigned long long>(p.planner_can.counters().send_would_block),
              static_cast<unsigned long long>(p.planner.counters().frames_sent),
              static_cast<unsigned long long>(p.planner.counters().frames_retransmitted));
}

TEST_F(Controllers, ReceiveOverrunIsRecoveredByRetransmission) {
  // The control host's socket gets the smallest receive buffer the kernel allows, and the
  // bus runs without bus time on can0: a burst overflows the reader, as a slow host's does.
  ASSERT_EQ(test::sh("tc qdisc del dev can0 root"), 0);
  Pair p(/*host_receive_buffer_bytes=*/1);
  ASSERT_TRUE(p.up());
  const std::vector<std::vector<std::uint8_t>> larges = {pattern(4096, 3), pattern(4096, 4), pattern(4096, 5)};
  std::vector<AppMessage> sent;
  ASSERT_TRUE(send_all(p, 100, larges, sent, [](std::size_t) {}));
  EXPECT_GT(p.host_can.counters().dropped_by_kernel, 0u) << "the receive buffer never overflowed";
  EXPECT_GT(p.planner.counters().frames_retransmitted, 0u);
  EXPECT_EQ(p.host_rx.messages, sent);
  EXPECT_EQ(p.host_rx.large, larges);
  std::printf("can1: kernel drops %llu; can0 retransmitted %llu of %llu frames\n",
              static_cast<unsigned long long>(p.host_can.counters().dropped_by_kernel),
              static_cast<unsigned long long>(p.planner.counters().frames_retransmitted),
              static_cast<unsigned long long>(p.planner.counters().frames_sent));
}

TEST_F(Controllers, CablePulledAndReplugged) {
  Pair p;
  ASSERT_TRUE(p.up());
  // After the 40th delivery (a protocol event, not a time), can0 goes down for 3 s — what
  // `ip link set can0 down; sleep 3; ip link set can0 up` does — while both ends keep running.
  bool unplugged = false;
  std::vector<AppMessage> sent;
  const bool done = send_all(p, 120, {pattern(3000, 6)}, sent, [&](std::size_t delivered) {
    if (unplugged || delivered < 40) return;
    unplugged = true;
    ASSERT_EQ(test::run_while_pumping(p.loop, "ip link set can0 down && sleep 3 && ip link set can0 up"), 0);
  });
  ASSERT_TRUE(unplugged);
  ASSERT_TRUE(done) << p.host_rx.messages.size() << " of 120 delivered after the cable came back";
  const auto& t = p.planner_can.counters();
  EXPECT_GT(t.send_failed + t.receive_failed, 0u) << "can0 never reported it was down";
  EXPECT_EQ(p.host_rx.messages, sent);  // exactly once, in order, across the outage
  EXPECT_EQ(p.host_rx.large.size(), 1u);
  std::printf("can0 while down: %llu failed sends, %llu failed receives; link down events %llu/%llu\n",
              static_cast<unsigned long long>(t.send_failed), static_cast<unsigned long long>(t.receive_failed),
              static_cast<unsigned long long>(p.planner.counters().link_down),
              static_cast<unsigned long long>(p.host.counters().link_down));
}

}  // namespace
}  // namespace rig::link
