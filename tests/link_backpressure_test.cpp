// ENOBUFS end to end (label can): the planner's interface has a tiny driver queue (netem,
// 8 frames, 50 ms delay), so its bursts are refused by the kernel with ENOBUFS. The
// session must back off and retry — every accepted message delivered exactly once, in
// order — never lose a message the kernel refused.
#include <gtest/gtest.h>

#include "link/messages.hpp"
#include "link/session.hpp"
#include "tests/can_test_support.hpp"

namespace rig::link {
namespace {

struct Collector final : LinkListener {
  std::vector<AppMessage> messages;
  std::vector<std::uint8_t> large;
  void on_message(const AppMessage& m) override { messages.push_back(m); }
  void on_large_message(LargeKind, std::span<const std::uint8_t> b) override {
    large.assign(b.begin(), b.end());
  }
  void on_link_event(const LinkEvent&) override {}
};

TEST(LinkBackPressure, EnobufsIsRetriedAndNothingAcceptedIsLost) {
  RIG_REQUIRE_CAN("vcan0");
  test::ScopedLink links;
  ASSERT_TRUE(links.add_vcan("rigbp0"));
  ASSERT_EQ(test::sh("tc qdisc add dev rigbp0 root netem delay 50ms limit 8"), 0);
  constexpr std::uint8_t kNode = 4;
  SocketCanTransport planner_can(SocketCanOptions{
      .interface = "rigbp0", .filters = {to_id_filter(kPlannerRxFilter)}});
  SocketCanTransport host_can(SocketCanOptions{
      .interface = "rigbp0", .filters = {to_id_filter(control_host_rx_filter(kNode))}});
  Collector planner_rx, host_rx;
  LinkConfig pc{.role = Role::Planner, .control_host_node = kNode, .local_epoch = 300,
                .link_timeout_us = 5'000'000};
  LinkConfig hc = pc;
  hc.role = Role::ControlHost;
  hc.local_epoch = 400;
  LinkEndpoint planner(planner_can, planner_rx, pc);
  LinkEndpoint host(host_can, host_rx, hc);
  EndpointLoop loop;
  loop.add(planner, planner_can);
  loop.add(host, host_can);
  ASSERT_TRUE(loop.run_until([&] { return planner.is_up() && host.is_up(); }, 30'000'000));

  constexpr int kActions = 60;
  std::vector<std::uint8_t> update(600);
  for (std::size_t i = 0; i < update.size(); ++i) update[i] = static_cast<std::uint8_t>(i * 3);
  std::vector<AppMessage> sent;
  bool large_accepted = false;
  const bool done = loop.run_until(
      [&] {
        const std::uint64_t now = monotonic_now_us();
        if (!large_accepted) {
          large_accepted = planner.send_large(LargeKind::PlanUpdate, update, now) == SendStatus::Accepted;
        }
        while (sent.size() < kActions) {
          const ActionAssignMsg m{.action_id = static_cast<ActionId>(sent.size()),
                                  .action = route::Action::TurnRight,
                                  .state = {static_cast<int>(sent.size()), 1, route::Dir::N}};
          if (planner.send(m, now) != SendStatus::Accepted) break;
          sent.push_back(m);
        }
        return host_rx.messages.size() == kActions && host_rx.large.size() == update.size();
      },
      120'000'000);
  ASSERT_TRUE(done) << host_rx.messages.size() << " of " << kActions << " delivered";
  EXPECT_GT(planner_can.counters().send_would_block, 0u) << "netem's 8-frame queue never filled";
  EXPECT_EQ(planner.counters().tx_would_block, planner_can.counters().send_would_block);
  EXPECT_EQ(host_rx.messages, sent);
  EXPECT_EQ(host_rx.large, update);
  EXPECT_EQ(host.counters().messages_delivered, static_cast<std::uint64_t>(kActions));
  std::printf("ENOBUFS answers: %llu; planner frames sent %llu, retransmitted %llu\n",
              static_cast<unsigned long long>(planner_can.counters().send_would_block),
              static_cast<unsigned long long>(planner.counters().frames_sent),
              static_cast<unsigned long long>(planner.counters().frames_retransmitted));
}

}  // namespace
}  // namespace rig::link
