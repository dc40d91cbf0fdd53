// Zero heap allocations in the executive's steady-state loop, counted by replacing the
// global allocation functions of this test binary. Counting is per thread, so a robot
// served from another thread (remote_rig.hpp) may allocate as the robot process does.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "control_host/experiment_server.hpp"
#include "control_host/tests/remote_rig.hpp"
#include "link/inproc_bus.hpp"
#include "link/learn_wire.hpp"
#include "control_host/tests/rig_fixture.hpp"

namespace {
thread_local bool g_counting = false;
std::atomic<std::size_t> g_allocations{0};

void* counted_alloc(std::size_t n) {
  if (g_counting) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
    if (std::getenv("RIG_ALLOC_TRAP")) __builtin_trap();  // run under gdb to see who
  }
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) { return counted_alloc(n); }
void* operator new[](std::size_t n) { return counted_alloc(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try { return counted_alloc(n); } catch (...) { return nullptr; }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try { return counted_alloc(n); } catch (...) { return nullptr; }
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace rig::control {
namespace {

using route::Action;
using route::Dir;

TEST(Allocations, CounterSeesAnAllocation) {
  // The counter itself must work, or the zero below would prove nothing.
  g_allocations = 0;
  g_counting = true;
  auto* p = new int(3);
  g_counting = false;
  delete p;
  EXPECT_EQ(g_allocations.load(), 1u);
}

// Back and forth on x = 3 between (3,3) and (3,9): go-ahead, turn-around, ... — line
// following, decision points, turns and queue refills, well over 1000 ticks. Only the
// executive's tick is counted: the lockstep port renders the frame (OpenCV, which
// allocates) in wait_until_us, the hardware's side of the port.
TEST(Allocations, NoneInTheExecutiveLoopOverThousandsOfTicks) {
  std::vector<Action> list;
  for (int i = 0; i < 5; ++i) {
    list.push_back(Action::GoAhead);
    list.push_back(Action::TurnAround);
  }
  testing::Rig rig({3, 3, Dir::S}, list);
  std::uint64_t t_us = 0;
  g_allocations = 0;
  std::uint64_t ticks = 0;
  while (!rig.exec->finished() && ticks < 5000) {
    rig.port->wait_until_us(t_us);
    g_counting = true;
    rig.exec->tick();
    g_counting = false;
    t_us += 50'000;
    ++ticks;
  }
  EXPECT_GE(ticks, 1000u);
  EXPECT_EQ(g_allocations.load(), 0u) << "allocations inside Executive::tick over " << ticks << " ticks";
  ASSERT_EQ(rig.outcomes().size(), list.size());
  for (const auto& o : rig.outcomes()) EXPECT_TRUE(o.report.ok) << "action " << o.id;
  EXPECT_EQ(rig.exec->stats().decision_points, 5u);
}

// The control host's side of the remote port in lockstep, the whole loop counted — the
// Step round trip in wait_until_us (probes and wheels out, clock, encoders and frame in,
// straight into the bound buffer) and the tick that reads from it. The robot's thread
// renders and allocates uncounted, as the robot process would.
TEST(Allocations, NoneInTheRemotePortLoop) {
  std::vector<Action> list;
  for (int i = 0; i < 3; ++i) {
    list.push_back(Action::GoAhead);
    list.push_back(Action::TurnAround);
  }
  testing::RobotThread robot({3, 3, Dir::S}, {}, /*tell_lockstep=*/true);
  testing::RemoteRig rig(robot.name, {3, 3, Dir::S}, list);
  ASSERT_TRUE(rig.exec);
  std::uint64_t t_us = rig.port->now_us();
  g_allocations = 0;
  std::uint64_t ticks = 0;
  while (!rig.exec->finished() && ticks < 5000) {
    g_counting = true;
    rig.port->wait_until_us(t_us);
    rig.exec->tick();
    g_counting = false;
    t_us += 50'000;
    ++ticks;
  }
  EXPECT_GE(ticks, 500u);
  EXPECT_EQ(g_allocations.load(), 0u) << "allocations in the remote port's loop over " << ticks << " ticks";
  EXPECT_FALSE(rig.port->broken());
  EXPECT_EQ(rig.port->stats().steps, ticks);
  ASSERT_EQ(rig.outcomes().size(), list.size());
  for (const auto& o : rig.outcomes()) EXPECT_TRUE(o.report.ok) << "action " << o.id;
}


// The learning loop of `control_host learn-world`: every LearnAssign handled and its
// LearnReport sent by ExperimentServer (the arm's answer lands in fixed buffers), counted
// inside the server's handlers only — the planner's end and the in-process bus stand in
// for the other computer and the cable (whose sends are not counted: SocketCAN's do not
// allocate, the bus's deque does). 300 primitives, a third of them sent twice.
TEST(Allocations, NoneInTheExperimentServerOverHundredsOfPrimitives) {
  struct Arm final : Manipulator {  // a fixed world: every odd primitive applies
    std::uint32_t last = 0;
    int performed = 0;
    ArmResult apply(std::uint32_t n, std::string_view) override {
      if (n != last + 1) return {n == last ? ArmStatus::Repeat : ArmStatus::Refused, true, last, kFacts};
      last = n;
      ++performed;
      return {ArmStatus::Performed, n % 2 == 1, last, kFacts};
    }
    ArmResult query() override { return {ArmStatus::Repeat, true, last, kFacts}; }
    std::string_view kFacts = "(at-robby rooma) (free left) (free right) (at ball1 rooma)";
  } arm;
  struct Counting final : link::LinkListener {  // counts what the server does on this thread
    link::LinkListener& inner;
    explicit Counting(link::LinkListener& l) : inner(l) {}
    void on_message(const link::AppMessage& m) override { inner.on_message(m); }
    void on_large_message(link::LargeKind k, std::span<const std::uint8_t> b) override {
      g_counting = true;
      inner.on_large_message(k, b);
      g_counting = false;
    }
    void on_link_event(const link::LinkEvent& e) override { inner.on_link_event(e); }
  };
  struct Planner final : link::LinkListener {
    std::uint32_t answered = 0;
    void on_message(const link::AppMessage&) override {}
    void on_large_message(link::LargeKind, std::span<const std::uint8_t> b) override {
      link::LearnReport r;
      if (link::decode_learn_report(b, r).empty() && r.primitive == answered + 1) answered = r.primitive;
    }
    void on_link_event(const link::LinkEvent&) override {}
  } planner_side;
  // The cable: the in-process bus queues frames in a deque; SocketCAN, the control host's
  // real transport, does not allocate. Its sends are the cable's, not counted.
  struct Cable final : link::FrameTransport {
    link::FrameTransport& inner;
    explicit Cable(link::FrameTransport& t) : inner(t) {}
    link::SendResult send(const link::CanFrame& f) override {
      const bool was = g_counting;
      g_counting = false;
      const link::SendResult r = inner.send(f);
      g_counting = was;
      return r;
    }
    bool receive(link::CanFrame& f) override { return inner.receive(f); }
  };
  ExperimentServer server(arm);
  Counting counting(server);
  link::InprocBus bus(1, {});
  auto& a = bus.add_port();
  Cable b(bus.add_port());
  link::LinkConfig pc, hc;
  pc.role = link::Role::Planner;
  pc.local_epoch = 1;
  hc.role = link::Role::ControlHost;
  hc.local_epoch = 1;
  link::LinkEndpoint planner(a, planner_side, pc);
  link::LinkEndpoint host(b, counting, hc);
  std::uint64_t now = 0;
  server.attach(host, [&] { return now; });
  g_allocations = 0;
  auto step = [&] {
    now += 1000;
    bus.advance_to(now);
    link::CanFrame f;
    while (a.receive(f)) planner.on_frame(f, now);
    while (b.receive(f)) host.on_frame(f, now);
    planner.poll(now);
    host.poll(now);
    g_counting = true;
    server.poll();
    g_counting = false;
  };
  link::LearnBuffer buf;
  constexpr std::uint32_t kPrimitives = 300;
  for (std::uint32_t n = 1; n <= kPrimitives; ++n) {
    const std::size_t len = link::encode_learn_assign({n, 0, "(pick ball1 rooma left)"}, buf);
    for (int copy = 0; copy < (n % 3 == 0 ? 2 : 1); ++copy) {
      while (planner.send_large(link::LargeKind::LearnAssign, std::span(buf.data(), len), now) !=
             link::SendStatus::Accepted)
        step();
      for (int i = 0; i < 2000 && planner_side.answered < n; ++i) step();
      for (int i = 0; i < 20; ++i) step();  // a repeat is answered too (its report ignored)
    }
    ASSERT_EQ(planner_side.answered, n);
  }
  EXPECT_EQ(arm.performed, static_cast<int>(kPrimitives));
  EXPECT_EQ(server.repeats_answered(), static_cast<int>(kPrimitives / 3));
  EXPECT_EQ(g_allocations.load(), 0u) << "allocations in ExperimentServer over " << kPrimitives << " primitives";
}

}  // namespace
}  // namespace rig::control
