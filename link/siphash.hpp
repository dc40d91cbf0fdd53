// siphash: SipHash-2-4 (Aumasson and Bernstein, "SipHash: a fast short-input PRF", 2012)
// with a 128-bit key and a 64-bit tag, written out freestanding: no library, no heap, no
// OS, so that it builds for the bare-metal control host (issue 27) as for Linux. It is the
// function libsodium's crypto_shorthash computes, which link/auth.cpp uses today on Linux;
// link/tests/siphash_test.cpp holds the two against each other and against the paper's
// test vector. (auth.cpp does not use this file yet: the firmware's link port will.)
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace rig::link {

constexpr std::size_t kSipHashKeyBytes = 16;
constexpr std::size_t kSipHashTagBytes = 8;

// The tag of `message` under `key`, as 8 bytes (little-endian, as crypto_shorthash writes it).
std::array<std::uint8_t, kSipHashTagBytes> siphash24(std::span<const std::uint8_t> message,
                                                      std::span<const std::uint8_t, kSipHashKeyBytes> key);

// Compares the first n bytes of a and b in time independent of their contents.
bool equal_constant_time(const std::uint8_t* a, const std::uint8_t* b, std::size_t n);

}  // namespace rig::link
