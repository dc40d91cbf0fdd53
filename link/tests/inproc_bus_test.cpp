// The in-process test bus: broadcast semantics and that each fault hook does what it says,
// reproducibly per seed.
#include <gtest/gtest.h>

#include <vector>

#include "link/inproc_bus.hpp"

namespace rig::link {
namespace {

CanFrame numbered(std::uint8_t i) {
  CanFrame f;
  f.id = 0x100 + i;
  f.len = 2;
  f.data[0] = i;
  f.data[1] = static_cast<std::uint8_t>(~i);
  return f;
}

std::vector<CanFrame> drain(FrameTransport& t) {
  std::vector<CanFrame> out;
  CanFrame f;
  while (t.receive(f)) out.push_back(f);
  return out;
}

TEST(InprocBus, BroadcastsToOthersOnly) {
  InprocBus bus(1, {});
  auto& a = bus.add_port();
  auto& b = bus.add_port();
  auto& c = bus.add_port();
  ASSERT_EQ(a.send(numbered(1)), SendResult::Sent);
  EXPECT_TRUE(drain(a).empty());
  EXPECT_EQ(drain(b).size(), 1u);
  EXPECT_EQ(drain(c).size(), 1u);
}

std::vector<CanFrame> run(std::uint64_t seed, const BusFaults& faults, int n) {
  InprocBus bus(seed, faults, 1'000'000);
  auto& a = bus.add_port();
  auto& b = bus.add_port();
  for (int i = 0; i < n; ++i) {
    bus.advance_to(static_cast<std::uint64_t>(i) * 10);
    while (a.send(numbered(static_cast<std::uint8_t>(i))) == SendResult::WouldBlock) {
    }
  }
  bus.advance_to(1'000'000'000);
  return drain(b);
}

TEST(InprocBus, SameSeedSameRunOtherSeedOtherRun) {
  BusFaults f;
  f.drop = 0.3;
  f.duplicate = 0.1;
  f.reorder = 0.2;
  f.corrupt = 0.05;
  const auto r1 = run(7, f, 200), r2 = run(7, f, 200), r3 = run(8, f, 200);
  ASSERT_EQ(r1.size(), r2.size());
  for (std::size_t i = 0; i < r1.size(); ++i) {
    EXPECT_EQ(r1[i].id, r2[i].id);
    EXPECT_EQ(r1[i].data, r2[i].data);
  }
  bool differs = r1.size() != r3.size();
  for (std::size_t i = 0; !differs && i < r1.size(); ++i) differs = r1[i].data != r3[i].data;
  EXPECT_TRUE(differs);
}

TEST(InprocBus, EachFaultHookActs) {
  const int n = 2000;
  {
    BusFaults f;
    f.drop = 0.3;
    const auto got = run(1, f, n);
    EXPECT_NEAR(static_cast<double>(got.size()) / n, 0.7, 0.05);
  }
  {
    BusFaults f;
    f.duplicate = 0.1;
    const auto got = run(2, f, n);
    EXPECT_NEAR(static_cast<double>(got.size()) / n, 1.1, 0.03);
  }
  {
    BusFaults f;
    f.reorder = 0.2;
    f.reorder_max_frames = 3;
    const auto got = run(3, f, n);
    ASSERT_EQ(got.size(), static_cast<std::size_t>(n));  // nothing lost, only late
    int inversions = 0, max_lateness = 0;
    for (std::size_t i = 0; i < got.size(); ++i) {
      if (i > 0 && got[i].data[0] < got[i - 1].data[0] && got[i - 1].data[0] - got[i].data[0] < 100)
        ++inversions;
      // Position vs. number (mod 256 wrap avoided by looking at small differences).
      const int lateness = static_cast<int>(i % 256) - got[i].data[0];
      if (lateness > 0 && lateness < 100) max_lateness = std::max(max_lateness, lateness);
    }
    EXPECT_GT(inversions, 100);
    EXPECT_LE(max_lateness, 3 + 3);  // bounded by reorder_max_frames (plus held neighbours)
  }
  {
    BusFaults f;
    f.corrupt = 0.5;
    const auto got = run(4, f, n);
    int damaged = 0;
    for (const auto& fr : got)
      if (fr.data[1] != static_cast<std::uint8_t>(~fr.data[0]) || (fr.id & 0x7FF) - 0x100 != fr.data[0])
        ++damaged;
    EXPECT_NEAR(static_cast<double>(damaged) / n, 0.5, 0.06);
  }
  {
    BusFaults f;
    f.would_block = 0.5;
    InprocBus bus(5, f);
    auto& a = bus.add_port();
    auto& b = bus.add_port();
    int blocked = 0;
    for (int i = 0; i < n; ++i)
      if (a.send(numbered(1)) == SendResult::WouldBlock) ++blocked;
    EXPECT_NEAR(static_cast<double>(blocked) / n, 0.5, 0.05);
    EXPECT_EQ(drain(b).size(), static_cast<std::size_t>(n - blocked));  // refused = not sent
  }
}

TEST(InprocBus, PartitionCutsBothWaysForItsWindow) {
  InprocBus bus(1, {});
  auto& a = bus.add_port();
  auto& b = bus.add_port();
  bus.partition(100, 200);
  bus.advance_to(99);
  a.send(numbered(1));
  bus.advance_to(100);
  a.send(numbered(2));
  b.send(numbered(3));
  bus.advance_to(199);
  a.send(numbered(4));
  bus.advance_to(200);
  a.send(numbered(5));
  const auto got = drain(b);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].data[0], 1);
  EXPECT_EQ(got[1].data[0], 5);
  EXPECT_TRUE(drain(a).empty());
}

}  // namespace
}  // namespace rig::link
