// FixedRing against std::deque as the oracle: random operation sequences, every
// observable checked after every operation.
#include <gtest/gtest.h>

#include <deque>
#include <random>
#include <string>

#include "util/fixed_ring.hpp"

namespace rig::util {
namespace {

template <class T, std::size_t N>
void expect_same(const FixedRing<T, N>& ring, const std::deque<T>& oracle) {
  ASSERT_EQ(ring.size(), oracle.size());
  EXPECT_EQ(ring.empty(), oracle.empty());
  EXPECT_EQ(ring.full(), oracle.size() == N);
  for (std::size_t i = 0; i < oracle.size(); ++i) ASSERT_EQ(ring[i], oracle[i]) << "index " << i;
  if (!oracle.empty()) {
    EXPECT_EQ(ring.front(), oracle.front());
    EXPECT_EQ(ring.back(), oracle.back());
  }
}

// Random pushes, pops, erasures, clears and writes through the references; the ring
// must stay equal to the deque, and wrap around many times on the way.
template <class T, std::size_t N, class Make>
void random_walk(std::uint64_t seed, Make make) {
  std::mt19937_64 rng(seed);
  FixedRing<T, N> ring;
  std::deque<T> oracle;
  for (int step = 0; step < 20000; ++step) {
    const int op = static_cast<int>(rng() % 100);
    if (op < 45) {
      if (oracle.size() == N) continue;
      const T value = make(rng());
      ring.push_back(value);
      oracle.push_back(value);
    } else if (op < 85) {
      if (oracle.empty()) continue;
      ring.pop_front();
      oracle.pop_front();
    } else if (op < 93) {
      if (oracle.empty()) continue;
      const std::size_t at = rng() % oracle.size();
      ring.erase(at);
      oracle.erase(oracle.begin() + static_cast<std::ptrdiff_t>(at));
    } else if (op < 99) {
      if (oracle.empty()) continue;
      const std::size_t at = rng() % oracle.size();
      const T value = make(rng());
      ring[at] = value;
      oracle[at] = value;
    } else {
      ring.clear();
      oracle.clear();
    }
    expect_same(ring, oracle);
    if (::testing::Test::HasFatalFailure()) return;
  }
}

TEST(FixedRing, MatchesDequeOnRandomOperations) {
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    random_walk<int, 1>(seed, [](std::uint64_t r) { return static_cast<int>(r % 1000); });
    random_walk<int, 8>(seed, [](std::uint64_t r) { return static_cast<int>(r % 1000); });
    random_walk<std::string, 5>(seed, [](std::uint64_t r) { return std::to_string(r); });
  }
}

TEST(FixedRing, KeepsTheNewestWhenTheCallerPopsTheOldest) {
  FixedRing<int, 3> recent;
  for (int i = 1; i <= 7; ++i) {
    if (recent.full()) recent.pop_front();
    recent.push_back(i);
  }
  ASSERT_EQ(recent.size(), 3u);
  EXPECT_EQ(recent[0], 5);
  EXPECT_EQ(recent[2], 7);
}

TEST(FixedRing, CapacityIsACompileTimeFactAndTheRingHoldsItsValuesInPlace) {
  static_assert(FixedRing<int, 16>::capacity() == 16);
  static_assert(sizeof(FixedRing<std::uint8_t, 64>) <= 64 + 2 * sizeof(std::size_t));
}

}  // namespace
}  // namespace rig::util
