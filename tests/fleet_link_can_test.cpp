// FleetLink on real SocketCAN (label can: vxcan in tools/canvm): one planner socket with
// kPlannerRxFilter serving three control-host endpoints, each on its own socket with its
// node's filter, as three processes would be, on one bus (a vxcan pair) with 10% netem
// loss each way. Node
// 2's control host restarts mid-run (a new socket and epoch); then a fourth control host
// claims node 3. The kernel's filters and the node field of the id do the demultiplexing.
#include <gtest/gtest.h>

#include <array>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "link/fleet_link.hpp"
#include "link/tests/fleet_link_support.hpp"
#include "link/messages.hpp"
#include "tests/can_test_support.hpp"

namespace rig::link {
namespace {

using fleet_test::range;
using fleet_test::Recorder;


// A control host process: its own socket (node filter), endpoint and epoch.
struct Host {
  Host(const std::string& iface, std::uint8_t node, std::uint16_t epoch, int first)
      : can(SocketCanOptions{.interface = iface, .filters = {to_id_filter(control_host_rx_filter(node))}}),
        ep(can, rx, LinkConfig{.role = Role::ControlHost, .control_host_node = node, .local_epoch = epoch,
                               .link_timeout_us = 3'000'000}),
        first_number(first) {}
  void pump(std::uint64_t now) {
    CanFrame f;
    while (can.receive(f)) ep.on_frame(f, now);
    ep.poll(now);
  }
  SocketCanTransport can;
  Recorder rx;
  LinkEndpoint ep;
  int first_number;
  int sent = 0;
};

constexpr int kMessages = 50;

TEST(FleetLinkCan, ThreeControlHostsOnOneVcanWithLossARestartAndATwin) {
  RIG_REQUIRE_CAN("vcan0");
  test::ScopedLink links;
  // The planner on one end of a vxcan pair, every control host on the other: netem on
  // each end loses 10% of what crosses (on one vcan the kernel loops frames between
  // sockets before any qdisc, so netem there would lose nothing).
  const std::string plan_if = "rigflp", iface = "rigflc";
  ASSERT_TRUE(links.add_vxcan_pair(plan_if, iface));
  ASSERT_EQ(test::sh("tc qdisc add dev " + plan_if + " root netem loss 10%"), 0);
  ASSERT_EQ(test::sh("tc qdisc add dev " + iface + " root netem loss 10%"), 0);
  SocketCanTransport planner_can(SocketCanOptions{.interface = plan_if, .filters = {to_id_filter(kPlannerRxFilter)}});
  ASSERT_TRUE(planner_can.is_open()) << planner_can.open_error();
  auto fleet = std::make_unique<FleetLink>(planner_can);
  std::map<int, std::string> conflicts;
  fleet->set_conflict_handler([&](std::uint8_t n, const std::string& m) { conflicts[n] = m; });
  std::array<Recorder, 4> planner_rx;
  std::array<int, 4> planner_sent{};
  std::array<std::unique_ptr<Host>, 4> hosts;
  std::unique_ptr<Host> retired, twin;
  for (std::uint8_t n = 1; n <= 3; ++n) {
    // Link timeouts of seconds: the VM's emulated CPU may stall a loop for a while.
    ASSERT_EQ(fleet->add_node(n, planner_rx[n], LinkConfig{.local_epoch = 100, .link_timeout_us = 3'000'000}), "");
    hosts[n] = std::make_unique<Host>(iface, n, static_cast<std::uint16_t>(200 + n), 0);
    ASSERT_TRUE(hosts[n]->can.is_open()) << hosts[n]->can.open_error();
  }
  auto all_done = [&] {
    for (std::uint8_t n = 1; n <= 3; ++n) {
      const Host& h = *hosts[n];
      if (static_cast<int>(planner_rx[n].got.size()) < (n == 2 ? 1 : kMessages) || h.rx.got.empty() ||
          h.rx.got.back() != kMessages - 1)
        return false;
      if (planner_rx[n].got.back() != h.first_number + kMessages - 1) return false;
    }
    return true;
  };
  const std::uint64_t start = monotonic_now_us();
  std::uint64_t last_send = 0;
  while (!all_done() && monotonic_now_us() - start < 120'000'000) {
    fleet->step(1'000);
    const std::uint64_t now = monotonic_now_us();
    for (std::uint8_t n = 1; n <= 3; ++n) hosts[n]->pump(now);
    if (now - last_send < 2'000) continue;
    last_send = now;
    for (std::uint8_t n = 1; n <= 3; ++n) {
      if (planner_sent[n] < kMessages &&
          fleet->endpoint(n)->send(ActionAssignMsg{static_cast<ActionId>(planner_sent[n]), route::Action::GoAhead,
                                                   {1, 1, route::Dir::E}},
                                   now) == SendStatus::Accepted)
        ++planner_sent[n];
      Host& h = *hosts[n];
      if (h.sent < kMessages &&
          h.ep.send(ExecReportMsg{.action_id = static_cast<ActionId>(h.first_number + h.sent)}, now) ==
              SendStatus::Accepted)
        ++h.sent;
    }
    if (!retired && hosts[2]->rx.got.size() >= 30) {  // node 2's control host restarts
      retired = std::move(hosts[2]);
      hosts[2] = std::make_unique<Host>(iface, 2, 250, 500);
    }
  }
  ASSERT_TRUE(all_done()) << "not every message arrived within 120 s";
  ASSERT_TRUE(retired);
  for (std::uint8_t n : {1, 3}) {
    SCOPED_TRACE("node " + std::to_string(n));
    EXPECT_EQ(planner_rx[n].got, range(0, kMessages));
    EXPECT_EQ(hosts[n]->rx.got, range(0, kMessages));
    EXPECT_TRUE(planner_rx[n].only_link_up());
    EXPECT_TRUE(hosts[n]->rx.only_link_up());
  }
  // Node 2: each incarnation got a consecutive run, disjoint; the new one to the end.
  EXPECT_EQ(retired->rx.got, range(0, static_cast<int>(retired->rx.got.size())));
  const auto& new_got = hosts[2]->rx.got;
  ASSERT_FALSE(new_got.empty());
  EXPECT_GE(new_got.front(), static_cast<int>(retired->rx.got.size()));
  EXPECT_EQ(new_got, range(new_got.front(), static_cast<int>(new_got.size())));
  const auto& up = planner_rx[2].got;
  std::size_t split = 0;
  while (split < up.size() && up[split] < 500) ++split;
  EXPECT_EQ(std::vector<int>(up.begin(), up.begin() + static_cast<long>(split)), range(0, static_cast<int>(split)));
  EXPECT_EQ(std::vector<int>(up.begin() + static_cast<long>(split), up.end()), range(500, kMessages));
  EXPECT_TRUE(conflicts.empty());
  // The loss was real: every session had to retransmit.
  for (std::uint8_t n = 1; n <= 3; ++n) EXPECT_GT(fleet->endpoint(n)->counters().frames_retransmitted, 0u) << int(n);

  // A fourth control host started with node 3: a clear error within a few heartbeats.
  twin = std::make_unique<Host>(iface, 3, 0x0999, 900);
  const std::uint64_t twin_start = monotonic_now_us();
  while (conflicts.empty() && monotonic_now_us() - twin_start < 30'000'000) {
    fleet->step(1'000);
    const std::uint64_t now = monotonic_now_us();
    for (std::uint8_t n = 1; n <= 3; ++n) hosts[n]->pump(now);
    twin->pump(now);
  }
  ASSERT_EQ(conflicts.size(), 1u);
  EXPECT_NE(conflicts.at(3).find("node 3 is claimed by two control hosts"), std::string::npos) << conflicts.at(3);
  EXPECT_NE(conflicts.at(3).find("0x0999"), std::string::npos) << conflicts.at(3);
  EXPECT_TRUE(fleet->in_conflict(3));
  EXPECT_FALSE(fleet->in_conflict(1));
  EXPECT_FALSE(fleet->in_conflict(2));
}

}  // namespace
}  // namespace rig::link
