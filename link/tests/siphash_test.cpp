// The freestanding SipHash-2-4 (link/siphash.hpp, for the firmware) against libsodium's
// crypto_shorthash (what link/auth.cpp uses on Linux), on seeded keys and messages of every
// length 0..256 (every tail length, several blocks), and the SipHash paper's test vector.
#include <gtest/gtest.h>
#include <sodium.h>

#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include "link/siphash.hpp"

namespace rig::link {
namespace {

static_assert(kSipHashKeyBytes == crypto_shorthash_KEYBYTES);
static_assert(kSipHashTagBytes == crypto_shorthash_BYTES);

TEST(SipHash, PaperTestVector) {
  // Appendix A of the SipHash paper: key 00 01 .. 0f, message 00 01 .. 0e (15 bytes),
  // tag 0xa129ca6149be45e5 (little-endian bytes e5 45 be 49 61 ca 29 a1).
  std::array<std::uint8_t, 16> key{};
  for (std::size_t i = 0; i < key.size(); ++i) key[i] = static_cast<std::uint8_t>(i);
  std::array<std::uint8_t, 15> msg{};
  for (std::size_t i = 0; i < msg.size(); ++i) msg[i] = static_cast<std::uint8_t>(i);
  const auto tag = siphash24(msg, key);
  const std::array<std::uint8_t, 8> want{0xe5, 0x45, 0xbe, 0x49, 0x61, 0xca, 0x29, 0xa1};
  EXPECT_EQ(tag, want);
}

TEST(SipHash, SameAsLibsodiumOnSeededInputs) {
  ASSERT_GE(sodium_init(), 0);
  std::mt19937 rng(2027);
  std::uniform_int_distribution<int> byte(0, 255);
  int compared = 0;
  for (int round = 0; round < 8; ++round) {
    std::array<std::uint8_t, 16> key{};
    for (auto& k : key) k = static_cast<std::uint8_t>(byte(rng));
    for (std::size_t len = 0; len <= 256; ++len) {
      std::vector<std::uint8_t> msg(len);
      for (auto& m : msg) m = static_cast<std::uint8_t>(byte(rng));
      std::array<std::uint8_t, crypto_shorthash_BYTES> want{};
      crypto_shorthash(want.data(), msg.data(), msg.size(), key.data());
      ASSERT_EQ(siphash24(msg, key), want) << "length " << len << " round " << round;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 8 * 257);
}

TEST(SipHash, ConstantTimeCompareAgreesWithSodiumMemcmp) {
  std::array<std::uint8_t, 6> a{1, 2, 3, 4, 5, 6}, b = a;
  EXPECT_TRUE(equal_constant_time(a.data(), b.data(), a.size()));
  EXPECT_EQ(sodium_memcmp(a.data(), b.data(), a.size()), 0);
  for (std::size_t i = 0; i < b.size(); ++i) {
    b = a;
    b[i] ^= 0x80;
    EXPECT_FALSE(equal_constant_time(a.data(), b.data(), a.size())) << i;
    EXPECT_NE(sodium_memcmp(a.data(), b.data(), a.size()), 0);
  }
  EXPECT_TRUE(equal_constant_time(a.data(), b.data(), 0));
}

}  // namespace
}  // namespace rig::link
