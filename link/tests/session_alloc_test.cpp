// The session's memory contract (session.hpp): no allocation at all in steady state —
// sending, receiving, acknowledging, retransmitting, segmenting and reassembling — and a
// fixed footprint. Global operator new is replaced in this binary to count allocations.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>

#include "link/describe.hpp"
#include "link/session.hpp"

namespace {
std::atomic<std::uint64_t> g_allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace rig::link {
namespace {

// A fixed-size, allocation-free one-way frame queue, with a deterministic loss pattern so
// the retransmission path runs too.
struct Ring {
  std::array<CanFrame, 512> frames{};
  std::size_t head = 0, tail = 0;
  std::uint64_t offered = 0;
  bool push(const CanFrame& f) {
    if (++offered % 7 == 0) return true;  // every 7th frame is lost on the wire
    if (tail - head == frames.size()) return false;
    frames[tail++ % frames.size()] = f;
    return true;
  }
  bool pop(CanFrame& f) {
    if (head == tail) return false;
    f = frames[head++ % frames.size()];
    return true;
  }
};

struct RingPort final : FrameTransport {
  Ring& out;
  Ring& in;
  RingPort(Ring& o, Ring& i) : out(o), in(i) {}
  SendResult send(const CanFrame& f) override {
    return out.push(f) ? SendResult::Sent : SendResult::WouldBlock;
  }
  bool receive(CanFrame& f) override { return in.pop(f); }
};

struct CountingListener final : LinkListener {
  std::uint64_t messages = 0, large = 0, large_bytes = 0, events = 0;
  void on_message(const AppMessage&) override { ++messages; }
  void on_large_message(LargeKind, std::span<const std::uint8_t> b) override {
    ++large;
    large_bytes += b.size();
  }
  void on_link_event(const LinkEvent&) override { ++events; }
};

// With `auth`, the authenticated link (PROTOCOL.md §11): MACs on every frame, no heap either.
void steady_state(bool auth) {
  Ring down, up;
  RingPort planner_port(down, up), host_port(up, down);
  CountingListener pl, hl;
  LinkConfig pc;
  pc.role = Role::Planner;
  pc.control_host_node = 2;
  pc.local_epoch = 10;
  LinkConfig hc = pc;
  hc.role = Role::ControlHost;
  hc.local_epoch = 20;
  if (auth) {
    pc.auth = AuthKey{};
    hc.auth = pc.auth;
  }
  LinkEndpoint planner(planner_port, pl, pc);
  LinkEndpoint host(host_port, hl, hc);
  static std::array<std::uint8_t, kMaxLargeMessage> map{};
  for (std::size_t i = 0; i < map.size(); ++i) map[i] = static_cast<std::uint8_t>(i * 7);

  std::uint64_t now = 0;
  int assigned = 0, reported = 0;
  auto run = [&](int steps) {
    for (int t = 0; t < steps; ++t) {
      now += 1000;
      const ActionAssignMsg a{static_cast<ActionId>(assigned % 2048), route::Action::GoAhead,
                              {assigned % 1000, 3, route::Dir::S}};
      if (planner.send(a, now) == SendStatus::Accepted) ++assigned;
      const ExecReportMsg r{static_cast<ActionId>(reported % 2048), route::FailReason::None, 0, 1,
                            route::Dir::S, 0};
      if (host.send(r, now) == SendStatus::Accepted) ++reported;
      if (t % 500 == 0) planner.send_large(LargeKind::MapUpdate, map, now);
      CanFrame f;
      while (planner_port.receive(f)) planner.on_frame(f, now);
      planner.poll(now);
      while (host_port.receive(f)) host.on_frame(f, now);
      host.poll(now);
    }
  };
  run(2000);  // warm-up: handshake, first large messages
  ASSERT_TRUE(planner.is_up() && host.is_up());
  const std::uint64_t before = g_allocations.load();
  const std::uint64_t delivered_before = hl.messages, large_before = hl.large;
  run(10'000);
  EXPECT_EQ(g_allocations.load() - before, 0u);
  // And the loop really did work in that time.
  EXPECT_GT(hl.messages - delivered_before, 1000u);
  // Authenticated, every 7th frame lost also loses a frame's Auth frame: 27 % of pairs. The
  // large message then recovers by BlockAck rounds with a timeout in about half of them
  // (PROTOCOL.md §12.3), so fewer of the 20 offered maps get through than without a key.
  EXPECT_GE(hl.large - large_before, auth ? 5u : 10u);
  EXPECT_GT(planner.counters().frames_retransmitted, 100u);
  if (auth) {
    EXPECT_GT(host.counters().auth_verified, 1000u);
  }
  std::printf("steady state%s: %llu actions, %llu reports, %llu maps, %llu retransmissions, "
              "0 allocations\n", auth ? " (authenticated)" : "",
              static_cast<unsigned long long>(hl.messages - delivered_before),
              static_cast<unsigned long long>(pl.messages),
              static_cast<unsigned long long>(hl.large - large_before),
              static_cast<unsigned long long>(planner.counters().frames_retransmitted));
}

TEST(LinkSessionMemory, NoAllocationInSteadyState) { steady_state(false); }
TEST(LinkSessionMemory, NoAllocationInSteadyStateAuthenticated) { steady_state(true); }

TEST(LinkSessionMemory, FootprintIsFixedAndSmall) {
  std::printf("sizeof(LinkEndpoint) = %zu bytes\n", sizeof(LinkEndpoint));
  EXPECT_LT(sizeof(LinkEndpoint), 14u * 1024u);  // PROTOCOL.md §5.4: under 14 KiB (64-byte CAN FD slots)
}

}  // namespace
}  // namespace rig::link
