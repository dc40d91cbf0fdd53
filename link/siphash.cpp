#include "link/siphash.hpp"

namespace rig::link {
namespace {

constexpr std::uint64_t rotl(std::uint64_t x, int b) { return (x << b) | (x >> (64 - b)); }

std::uint64_t load_le64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

struct State {
  std::uint64_t v0, v1, v2, v3;
  void round() {
    v0 += v1; v1 = rotl(v1, 13); v1 ^= v0; v0 = rotl(v0, 32);
    v2 += v3; v3 = rotl(v3, 16); v3 ^= v2;
    v0 += v3; v3 = rotl(v3, 21); v3 ^= v0;
    v2 += v1; v1 = rotl(v1, 17); v1 ^= v2; v2 = rotl(v2, 32);
  }
  void absorb(std::uint64_t m) {  // c = 2 compression rounds
    v3 ^= m;
    round();
    round();
    v0 ^= m;
  }
};

}  // namespace

std::array<std::uint8_t, kSipHashTagBytes> siphash24(std::span<const std::uint8_t> message,
                                                      std::span<const std::uint8_t, kSipHashKeyBytes> key) {
  const std::uint64_t k0 = load_le64(key.data()), k1 = load_le64(key.data() + 8);
  // The initialisation constants spell "somepseudorandomlygeneratedbytes".
  State s{k0 ^ 0x736f6d6570736575ull, k1 ^ 0x646f72616e646f6dull, k0 ^ 0x6c7967656e657261ull,
          k1 ^ 0x7465646279746573ull};
  const std::size_t n = message.size();
  const std::size_t whole = n - n % 8;
  for (std::size_t i = 0; i < whole; i += 8) s.absorb(load_le64(message.data() + i));
  // The last block: the remaining bytes, and the length's low byte in the top byte.
  std::uint64_t last = static_cast<std::uint64_t>(n & 0xFF) << 56;
  for (std::size_t i = whole; i < n; ++i) last |= static_cast<std::uint64_t>(message[i]) << (8 * (i - whole));
  s.absorb(last);
  s.v2 ^= 0xFF;  // d = 4 finalisation rounds
  for (int i = 0; i < 4; ++i) s.round();
  const std::uint64_t tag = s.v0 ^ s.v1 ^ s.v2 ^ s.v3;
  std::array<std::uint8_t, kSipHashTagBytes> out{};
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = static_cast<std::uint8_t>(tag >> (8 * i));
  return out;
}

bool equal_constant_time(const std::uint8_t* a, const std::uint8_t* b, std::size_t n) {
  volatile std::uint8_t diff = 0;  // volatile: no early exit folded in by the compiler
  for (std::size_t i = 0; i < n; ++i) diff = static_cast<std::uint8_t>(diff | (a[i] ^ b[i]));
  return diff == 0;
}

}  // namespace rig::link
