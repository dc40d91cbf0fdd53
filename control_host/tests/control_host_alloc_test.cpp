// Zero heap allocations in the executive's steady-state loop, counted by replacing the
// global allocation functions of this test binary. Counting is per thread, so a robot
// served from another thread (remote_rig.hpp) may allocate as the robot process does.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "control_host/tests/remote_rig.hpp"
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

}  // namespace
}  // namespace rig::control
