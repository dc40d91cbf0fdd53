// EndpointLoop and RecordingTransport (label unit): two endpoints joined by a fixed-size
// in-memory wire deliver a stream in order through EndpointLoop, the recorder logs every
// frame, and — the control host's rule — the steady-state loop allocates nothing: this
// binary counts every operator new.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <sstream>
#include <string>

#include "link/candump_log.hpp"
#include "link/endpoint_loop.hpp"
#include "link/session.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace rig::link {
namespace {

// One direction of a wire: a fixed ring of frames, full -> WouldBlock, as a socket queue.
struct Ring {
  std::array<CanFrame, 64> frames{};
  std::size_t head = 0, count = 0;
};

class WireEnd final : public FrameTransport {
 public:
  WireEnd(Ring& out, Ring& in) : out_(out), in_(in) {}
  SendResult send(const CanFrame& f) override {
    if (out_.count == out_.frames.size()) return SendResult::WouldBlock;
    out_.frames[(out_.head + out_.count++) % out_.frames.size()] = f;
    return SendResult::Sent;
  }
  bool receive(CanFrame& f) override {
    if (in_.count == 0) return false;
    f = in_.frames[in_.head];
    in_.head = (in_.head + 1) % in_.frames.size();
    --in_.count;
    f.timestamp_us = realtime_now_us();
    return true;
  }

 private:
  Ring& out_;
  Ring& in_;
};

struct Counting final : LinkListener {
  std::array<ActionId, 4096> ids{};  // fixed: the listener must not allocate either
  std::size_t n = 0;
  void on_message(const AppMessage& m) override {
    if (const auto* a = std::get_if<ActionAssignMsg>(&m)) ids[n++ % ids.size()] = a->action_id;
    if (const auto* r = std::get_if<ExecReportMsg>(&m)) ids[n++ % ids.size()] = r->action_id;
  }
  void on_large_message(LargeKind, std::span<const std::uint8_t>) override {}
  void on_link_event(const LinkEvent&) override {}
};

class EndpointLoopTest : public ::testing::Test {
 protected:
  Ring down, up;
  WireEnd planner_end{down, up}, host_end{up, down};
  std::FILE* log = std::tmpfile();
  CandumpRecorder recorder{log, "wire0"};
  RecordingTransport planner_recorded{planner_end, recorder};
  Counting planner_rx, host_rx;
  LinkEndpoint planner{planner_recorded, planner_rx,
                       LinkConfig{.role = Role::Planner, .control_host_node = 2, .local_epoch = 11}};
  LinkEndpoint host{host_end, host_rx,
                    LinkConfig{.role = Role::ControlHost, .control_host_node = 2, .local_epoch = 22}};
  EndpointLoop loop;

  void SetUp() override {
    ASSERT_NE(log, nullptr);
    ASSERT_TRUE(loop.add(planner, planner_recorded));
    ASSERT_TRUE(loop.add(host, host_end));
  }
  void TearDown() override { std::fclose(log); }

  // One request -> response round trip; false when it did not complete in 5 s.
  bool round_trip(ActionId aid) {
    const ActionAssignMsg m{.action_id = aid, .action = route::Action::GoAhead, .state = {1, 2, route::Dir::W}};
    bool sent = false, answered = false;
    const std::size_t host_before = host_rx.n, planner_before = planner_rx.n;
    return loop.run_until(
        [&] {
          const std::uint64_t now = monotonic_now_us();
          if (!sent) sent = planner.send(m, now) == SendStatus::Accepted;
          if (!answered && host_rx.n > host_before) {
            answered = host.send(ExecReportMsg{.action_id = aid}, now) == SendStatus::Accepted;
          }
          return planner_rx.n > planner_before;
        },
        5'000'000);
  }
};

TEST_F(EndpointLoopTest, DeliversInOrderAndRecordsEveryFrame) {
  ASSERT_TRUE(loop.run_until([&] { return planner.is_up() && host.is_up(); }, 5'000'000));
  for (ActionId i = 0; i < 50; ++i) ASSERT_TRUE(round_trip(i)) << i;
  ASSERT_EQ(host_rx.n, 50u);
  for (std::size_t i = 0; i < 50; ++i) {
    EXPECT_EQ(host_rx.ids[i], i);
    EXPECT_EQ(planner_rx.ids[i], i);
  }
  loop.run_for(50'000);
  recorder.flush();
  // Every frame the planner's transport took or delivered is in its log, and reads back.
  const std::uint64_t frames = planner.counters().frames_sent + planner.counters().frames_received;
  EXPECT_EQ(recorder.lines_written(), frames);
  std::rewind(log);
  std::string text;
  char buf[256];
  while (std::fgets(buf, sizeof buf, log)) text += buf;
  std::istringstream in(text);
  CandumpReader reader(in, "wire0.log");
  CandumpRecord r;
  std::uint64_t lines = 0, assigns_sent = 0;
  while (reader.next(r)) {
    ++lines;
    if (r.direction == FrameDirection::Sent && r.frame.id == make_can_id(MsgType::ActionAssign, Direction::Down, 2)) {
      ++assigns_sent;
    }
  }
  EXPECT_TRUE(reader.error().empty()) << reader.error();
  EXPECT_EQ(lines, frames);
  // A loss-free wire: each assign once, plus what the planner counted as retransmitted (a
  // slow machine, e.g. under ASan, can outlast the adaptive RTO's 10 ms floor).
  EXPECT_GE(assigns_sent, 50u);
  EXPECT_LE(assigns_sent, 50u + planner.counters().frames_retransmitted);
}

TEST_F(EndpointLoopTest, RunUntilGivesUpAtTheTimeout) {
  const std::uint64_t t0 = monotonic_now_us();
  EXPECT_FALSE(loop.run_until([] { return false; }, 30'000));
  EXPECT_GE(monotonic_now_us() - t0, 30'000u);
}

TEST_F(EndpointLoopTest, SteadyStateLoopAllocatesNothing) {
  {  // the counter counts (a control for the zero below)
    const long c0 = g_allocations.load();
    std::string* heap = new std::string(100, 'x');
    EXPECT_GE(g_allocations.load() - c0, 1);
    delete heap;
  }
  ASSERT_TRUE(loop.run_until([&] { return planner.is_up() && host.is_up(); }, 5'000'000));
  for (ActionId i = 0; i < 20; ++i) ASSERT_TRUE(round_trip(i));  // warm-up: stdio buffers
  const long before = g_allocations.load();
  for (ActionId i = 20; i < 220; ++i) {
    if (!round_trip(i)) {
      FAIL() << "round trip " << i;
    }
  }
  loop.run_for(250'000);  // heartbeats and idle steps too
  const long allocated = g_allocations.load() - before;
  EXPECT_EQ(allocated, 0) << "operator new called in the steady-state loop";
  // The recorder saw the traffic: each of the 200 round trips puts at least its ActionAssign
  // and its ExecReport on the wire (Acks are delayed and ride along, PROTOCOL.md §12.4).
  EXPECT_GE(recorder.lines_written(), 2u * 200u);
}

}  // namespace
}  // namespace rig::link
