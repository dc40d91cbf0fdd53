// The MAC of an authenticated frame (PROTOCOL.md §11.2): its input bytes, SipHash-2-4 over
// them truncated to kMacBytes, and the constant-time comparison. Freestanding (no
// libsodium, no heap, no OS: link/siphash.hpp), so the bare-metal control host builds it
// as the Linux hosts do; link/tests/auth_test.cpp holds every MAC to libsodium's
// crypto_shorthash over the bytes written out by hand. The key file and the epoch counter
// are auth.cpp's (Linux).
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "link/auth.hpp"
#include "link/can_id.hpp"
#include "link/siphash.hpp"

namespace rig::link {

static_assert(kAuthKeyBytes == kSipHashKeyBytes);
static_assert(kMacBytes <= kSipHashTagBytes);

namespace {

void put_le(std::array<std::uint8_t, kMaxMacInput>& out, std::size_t& n, std::uint64_t v,
            int bytes) {
  for (int i = 0; i < bytes; ++i) out[n++] = static_cast<std::uint8_t>(v >> (8 * i));
}

}  // namespace

std::size_t mac_input(const CanFrame& frame, std::uint16_t planner_epoch,
                      std::uint16_t host_epoch, std::uint64_t counter,
                      std::array<std::uint8_t, kMaxMacInput>& out) {
  std::size_t n = 0;
  put_le(out, n, frame.id & 0x7FFu, 2);
  out[n++] = frame.len;
  // Every byte but the crc8, which is a function of the rest. SegmentData has no crc8
  // (§12.1), classic or CAN FD, so it is covered whole: leaving its last byte out would let
  // a forger change the last payload byte of frames and fix the block and message CRC-16s
  // up, which are not cryptographic.
  const bool has_crc8 = frame.len > 0 && frame.len <= kClassicMaxLen &&
                        ((frame.id >> 5) & 0x1Fu) != static_cast<unsigned>(MsgType::SegmentData);
  const std::size_t covered = has_crc8 ? frame.len - 1u : frame.len;
  for (std::size_t i = 0; i < covered; ++i) out[n++] = frame.data[i];
  put_le(out, n, planner_epoch, 2);
  put_le(out, n, host_epoch, 2);
  put_le(out, n, counter, 8);
  return n;
}

Mac frame_mac(const AuthKey& key, const CanFrame& frame, std::uint16_t planner_epoch,
              std::uint16_t host_epoch, std::uint64_t counter) {
  std::array<std::uint8_t, kMaxMacInput> in{};
  const std::size_t n = mac_input(frame, planner_epoch, host_epoch, counter, in);
  const std::array<std::uint8_t, kSipHashTagBytes> full = siphash24(std::span(in.data(), n), key.bytes);
  Mac mac{};
  std::copy_n(full.begin(), kMacBytes, mac.begin());
  return mac;
}

bool mac_equal(const Mac& a, const Mac& b) {
  return equal_constant_time(a.data(), b.data(), kMacBytes);
}

}  // namespace rig::link
