// LinkActionSource under a stream of Cancels while its own session window cannot drain
// (the planner's acks do not get through): found by fuzzing, the outbox threw messages
// away once 48 were queued. Now the source applies back-pressure through the session
// (LinkListener::ready_for_message): every Cancel is answered exactly once, in order.
#include <gtest/gtest.h>

#include <vector>

#include "control_host/link_action_source.hpp"
#include "link/inproc_bus.hpp"
#include "link/session.hpp"

namespace rig {
namespace {

// Forwards to a bus port; while `block_acks`, acks addressed to this end are lost.
class AckBlockingPort final : public link::FrameTransport {
 public:
  explicit AckBlockingPort(link::FrameTransport& inner) : inner_(inner) {}
  link::SendResult send(const link::CanFrame& f) override { return inner_.send(f); }
  bool receive(link::CanFrame& out) override {
    while (inner_.receive(out)) {
      link::DecodedFrame d;
      if (block_acks && link::decode_frame(out, d) == link::FrameError::None &&
          d.type == link::MsgType::Ack) {
        ++acks_blocked;
        continue;
      }
      return true;
    }
    return false;
  }
  bool block_acks = true;
  int acks_blocked = 0;

 private:
  link::FrameTransport& inner_;
};

struct ConfirmCollector final : link::LinkListener {
  void on_message(const link::AppMessage& m) override {
    if (const auto* c = std::get_if<link::CancelConfirmMsg>(&m)) confirms.push_back(*c);
  }
  void on_large_message(link::LargeKind, std::span<const std::uint8_t>) override {}
  void on_link_event(const link::LinkEvent&) override {}
  std::vector<link::CancelConfirmMsg> confirms;
};

TEST(LinkSourceBackpressure, EveryCancelIsConfirmedOnceWhileTheWindowCannotDrain) {
  const route::RouteMap map = route::RouteMap(8, 8);
  link::InprocBus bus(1, {});
  link::FrameTransport& plan_port = bus.add_port();
  AckBlockingPort ctrl_port(bus.add_port());

  control::LinkActionSource source(map, nullptr);
  link::LinkConfig cc;
  cc.role = link::Role::ControlHost;
  cc.local_epoch = 7;
  link::LinkEndpoint ctrl(ctrl_port, source, cc);
  source.attach(ctrl);

  ConfirmCollector planner;
  link::LinkConfig pc;
  pc.role = link::Role::Planner;
  pc.local_epoch = 100;
  link::LinkEndpoint plan(plan_port, planner, pc);

  // Cancels of ids never assigned: each is settled at once and answered by one
  // CancelConfirm{first, 1, 1}. Far more than the outbox (96) and both windows (16) hold.
  constexpr int kCancels = 300;
  int sent = 0;
  for (std::uint64_t now = 1000; now < 30'000'000; now += 1000) {  // 1 ms steps
    if (now == 3'000'000) ctrl_port.block_acks = false;  // after 3 s the acks get through
    bus.advance_to(now);
    link::CanFrame f;
    while (plan_port.receive(f)) plan.on_frame(f, now);
    while (ctrl_port.receive(f)) ctrl.on_frame(f, now);
    while (sent < kCancels && plan.is_up() &&
           plan.send(link::CancelMsg{.first_action_id = static_cast<link::ActionId>(1 + sent), .count = 1},
                     now) == link::SendStatus::Accepted)
      ++sent;
    source.pump(now);
    plan.poll(now);
    ctrl.poll(now);
    if (planner.confirms.size() == kCancels) break;
  }
  EXPECT_GT(ctrl_port.acks_blocked, 0);
  EXPECT_EQ(sent, kCancels);
  EXPECT_EQ(source.stats().outbox_full, 0u) << "messages thrown away";
  EXPECT_EQ(source.stats().cancels, static_cast<std::uint32_t>(kCancels));
  ASSERT_EQ(planner.confirms.size(), static_cast<std::size_t>(kCancels));
  for (int i = 0; i < kCancels; ++i) {
    EXPECT_EQ(planner.confirms[i].first_action_id, 1 + i) << i;
    EXPECT_EQ(planner.confirms[i].count, 1) << i;
    EXPECT_EQ(planner.confirms[i].cancelled, 1) << i;
  }
  // The session held deliveries back instead of the source dropping what they caused.
  EXPECT_GT(ctrl.counters().deliveries_held, 0u);
}

}  // namespace
}  // namespace rig
