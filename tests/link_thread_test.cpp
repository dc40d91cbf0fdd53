// LinkThread on real SocketCAN (label can): the planner's session keeps acknowledging while
// its owner is busy on a delivery, and the bounded queue between them loses nothing.
// The owner here blocks on its first message until the test releases it — an event, not a
// time — so "acknowledged while the owner works" is checked without any clock: with the
// endpoint on the owner's thread (HostLink), no Ack could leave until the release.
#include <gtest/gtest.h>

#include <atomic>
#include <future>
#include <mutex>
#include <thread>

#include "link/fleet_link.hpp"
#include "link/host_link.hpp"
#include "link/link_thread.hpp"
#include "link/messages.hpp"
#include "tests/can_test_support.hpp"

namespace rig::link {
namespace {

constexpr std::uint8_t kNode = 7;

// The planner's owner: blocks in its first on_message until released; records everything.
class BlockingOwner final : public LinkListener {
 public:
  explicit BlockingOwner(std::shared_future<void> release) : release_(std::move(release)) {}
  void on_message(const AppMessage& m) override {
    if (!blocked_once_) {
      blocked_once_ = true;
      blocking_ = true;
      release_.wait();
      blocking_ = false;
    }
    std::lock_guard lock(mutex_);
    messages_.push_back(m);
  }
  void on_large_message(LargeKind, std::span<const std::uint8_t>) override {}
  void on_link_event(const LinkEvent&) override {}
  bool blocking() const { return blocking_; }
  std::vector<AppMessage> messages() const {
    std::lock_guard lock(mutex_);
    return messages_;
  }

 private:
  std::shared_future<void> release_;
  bool blocked_once_ = false;
  std::atomic<bool> blocking_{false};
  mutable std::mutex mutex_;
  std::vector<AppMessage> messages_;
};

struct Ignore final : LinkListener {
  void on_message(const AppMessage&) override {}
  void on_large_message(LargeKind, std::span<const std::uint8_t>) override {}
  void on_link_event(const LinkEvent&) override {}
};

ExecReportMsg report(std::uint32_t i) {
  return ExecReportMsg{.action_id = static_cast<ActionId>(i), .heading = route::Dir::E};
}

// The owner's thread: hands the planner's deliveries to the owner until destroyed, which
// releases the owner first (so a failed assertion never leaves a thread blocked).
class OwnerThread {
 public:
  template <class Link>
  OwnerThread(Link& link, std::promise<void>& release)
      : release_(release), thread_([this, &link] {
          while (!stop_) link.deliver(20'000);
        }) {}
  ~OwnerThread() {
    release();
    stop_ = true;
    thread_.join();
  }
  void release() {
    if (!released_) release_.set_value();
    released_ = true;
  }

 private:
  std::promise<void>& release_;
  bool released_ = false;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST(LinkThread, AcknowledgesWhileTheOwnerWorksAndLosesNothingPastItsQueue) {
  RIG_REQUIRE_CAN("vcan0");
  test::ScopedLink links;
  ASSERT_TRUE(links.add_vcan("rigthr0"));

  std::promise<void> release;
  BlockingOwner owner(release.get_future().share());
  ThreadedHostLink planner("rigthr0", Role::Planner, kNode, owner);
  ASSERT_TRUE(planner.ok()) << planner.error();
  Ignore host_rx;
  HostLink host("rigthr0", Role::ControlHost, kNode, host_rx);
  ASSERT_TRUE(host.ok()) << host.error();
  planner.start();
  OwnerThread owner_thread(planner, release);

  LinkEndpoint& ep = host.endpoint();
  ASSERT_TRUE(host.loop().run_until([&] { return ep.is_up() && planner.session().is_up(); }, 30'000'000));

  // 1. The first report reaches the owner, who blocks on it.
  ASSERT_EQ(ep.send(report(0), monotonic_now_us()), SendStatus::Accepted);
  ASSERT_TRUE(host.loop().run_until([&] { return owner.blocking(); }, 30'000'000));

  // 2. While it blocks, more reports go out and every one is acknowledged: the session
  //    runs without the owner. More are sent than the queue holds, so the queue fills and
  //    the planner's endpoint holds the rest unacknowledged (back-pressure).
  constexpr std::uint32_t kReports = LinkThread::kMaxQueued + 40;
  std::uint32_t sent = 1;
  const auto send_more = [&] {
    while (sent < kReports && ep.send(report(sent), monotonic_now_us()) == SendStatus::Accepted) ++sent;
  };
  // The end state is exact: one report with the owner, kMaxQueued queued, and the
  // sender's whole window held behind them (reached once the sender has read the Acks of
  // the queued ones; an unbounded queue would take all kReports).
  const bool held = host.loop().run_until(
      [&] {
        send_more();
        return planner.deliveries_queued_max() >= LinkThread::kMaxQueued && ep.tx_free_slots() == 0 &&
               sent >= 1 + LinkThread::kMaxQueued + kTxWindow;
      },
      60'000'000);
  ASSERT_TRUE(held) << "the queue never filled while the owner blocked: " << sent << " sent, "
                    << ep.counters().acks_received << " acks received, queue high-water mark "
                    << planner.deliveries_queued_max();
  EXPECT_TRUE(owner.blocking());
  EXPECT_EQ(planner.deliveries_queued_max(), LinkThread::kMaxQueued) << "the queue outgrew its bound";
  EXPECT_EQ(sent, 1 + LinkThread::kMaxQueued + kTxWindow);
  EXPECT_GE(ep.counters().acks_received, 1u);

  // 3. Released, the owner gets every report exactly once, in order.
  owner_thread.release();
  const bool all = host.loop().run_until(
      [&] {
        send_more();
        return owner.messages().size() == kReports;
      },
      60'000'000);
  ASSERT_TRUE(all) << owner.messages().size() << " of " << kReports << " delivered";
  const std::vector<AppMessage> got = owner.messages();
  for (std::uint32_t i = 0; i < kReports; ++i) EXPECT_EQ(got[i], AppMessage(report(i))) << "report " << i;
  EXPECT_EQ(planner.session().snapshot().counters.messages_delivered, kReports);
  std::printf("LinkThread: %u reports, queue high-water mark %llu, control host retransmitted %llu frames\n",
              kReports, static_cast<unsigned long long>(planner.deliveries_queued_max()),
              static_cast<unsigned long long>(ep.counters().frames_retransmitted));
}

// A fleet (ThreadedFleetLink, a slot per node): while robot 1's owner blocks, robot 2's
// session goes on acknowledging, and after the release each owner has its own node's
// reports, each once and in order (the slots never mix).
TEST(LinkThread, AFleetsSessionsAcknowledgeWhileOneRobotsOwnerWorks) {
  RIG_REQUIRE_CAN("vcan0");
  test::ScopedLink links;
  ASSERT_TRUE(links.add_vcan("rigthr1"));
  std::promise<void> release;
  BlockingOwner owner1(release.get_future().share());
  std::promise<void> never_blocks;
  never_blocks.set_value();
  BlockingOwner owner2(never_blocks.get_future().share());
  SocketCanTransport can(SocketCanOptions{.interface = "rigthr1", .filters = {to_id_filter(kPlannerRxFilter)}});
  ASSERT_TRUE(can.is_open()) << can.open_error();
  auto fleet = std::make_unique<ThreadedFleetLink>(can);
  ASSERT_EQ(fleet->add_node(1, owner1, LinkConfig{.local_epoch = 900}), "");
  ASSERT_EQ(fleet->add_node(2, owner2, LinkConfig{.local_epoch = 900}), "");
  EXPECT_NE(fleet->add_node(16, owner2, LinkConfig{.local_epoch = 900}), "");
  EXPECT_EQ(fleet->session(3), nullptr);
  Ignore rx1, rx2;
  HostLink host1("rigthr1", Role::ControlHost, 1, rx1), host2("rigthr1", Role::ControlHost, 2, rx2);
  ASSERT_TRUE(host1.ok() && host2.ok());
  LinkEndpoint &ep1 = host1.endpoint(), &ep2 = host2.endpoint();
  // Both control hosts stepped in turn until `done` (checked between rounds) or 60 s.
  const auto run_until = [&](auto done) {
    for (const std::uint64_t end = monotonic_now_us() + 60'000'000; monotonic_now_us() < end;) {
      if (done()) return true;
      host1.loop().step(1'000);
      host2.loop().step(1'000);
    }
    return done();
  };
  fleet->start();
  OwnerThread owner_thread(*fleet, release);
  ASSERT_TRUE(run_until([&] { return ep1.is_up() && ep2.is_up() && fleet->session(1)->is_up() && fleet->session(2)->is_up(); }));

  ASSERT_EQ(ep1.send(report(0), monotonic_now_us()), SendStatus::Accepted);
  ASSERT_TRUE(run_until([&] { return owner1.blocking(); }));
  constexpr std::uint32_t kReports = 10;  // fewer than a window: all can be in flight
  for (std::uint32_t i = 0; i < kReports; ++i) ASSERT_EQ(ep2.send(report(100 + i), monotonic_now_us()), SendStatus::Accepted);
  ASSERT_TRUE(run_until([&] { return ep2.tx_free_slots() == kTxWindow; }))
      << "robot 2's reports were not acknowledged while robot 1's owner worked";
  EXPECT_TRUE(owner1.blocking());
  EXPECT_TRUE(owner2.messages().empty()) << "one owner thread: robot 2's owner waits for robot 1's";

  owner_thread.release();
  ASSERT_TRUE(run_until([&] { return owner1.messages().size() == 1 && owner2.messages().size() == kReports; }));
  EXPECT_EQ(owner1.messages().front(), AppMessage(report(0)));
  const std::vector<AppMessage> got2 = owner2.messages();
  for (std::uint32_t i = 0; i < kReports; ++i) EXPECT_EQ(got2[i], AppMessage(report(100 + i))) << "report " << i;
  EXPECT_EQ(fleet->session(2)->snapshot().counters.messages_delivered, kReports);
  EXPECT_FALSE(fleet->in_conflict(1));
}

}  // namespace
}  // namespace rig::link
