// auth: authenticated frames (PROTOCOL.md §11) — the key, the per-key epoch counter that
// keeps freshness values from ever repeating across restarts, and the truncated MAC that
// an Auth frame carries for the frame before it.
//
// MAC = the first kMacBytes bytes of SipHash-2-4 (libsodium's crypto_shorthash, 128-bit
// key) over the byte string of mac_input(): the authenticated frame's id, length and data
// without its crc8, then the freshness value (planner epoch, host epoch, 64-bit counter).
// Pure and allocation-free once the key is loaded. The MAC (mac_input, frame_mac,
// mac_equal: auth_mac.cpp) is freestanding SipHash-2-4 (siphash.hpp, the function
// libsodium's crypto_shorthash computes, held to it by the tests); the key file and the
// epoch counter (auth.cpp) use POSIX files.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "link/can_frame.hpp"
#include "link/messages.hpp"

namespace rig::link {

constexpr std::size_t kAuthKeyBytes = 16;  // = crypto_shorthash_KEYBYTES
// Longest mac_input(): id (2) + len (1) + 64 data bytes (a CAN FD SegmentData frame) +
// epochs (4) + counter (8).
constexpr std::size_t kMaxMacInput = 79;
// The last epoch a counter file may hand out: after it the key must be replaced.
constexpr std::uint16_t kLastAuthEpoch = 0xFFFF;

struct AuthKey {
  std::array<std::uint8_t, kAuthKeyBytes> bytes{};
};

// Reads a key file: exactly kAuthKeyBytes raw bytes, a regular file with no permission bits
// for group or others. nullopt on success; otherwise "PATH: what is wrong" (never the key).
std::optional<std::string> load_auth_key(const std::string& path, AuthKey& out);

// The freshness state of one end under one key: "<key path>.planner.epoch" or
// "<key path>.node<N>.epoch" (an ASCII decimal epoch and a newline).
std::string auth_epoch_path(const std::string& key_path, bool planner, std::uint8_t node);
// Takes the next epoch from the counter file at `path` (1 when it does not exist), writes it
// back durably (temp file, fsync, rename, fsync of the directory) before returning, under an
// exclusive flock of "<path>.lock" (hosts started at once take turns), so no two
// incarnations under the key ever share an epoch. nullopt on success; else "PATH: what is wrong" — including an
// exhausted counter (kLastAuthEpoch handed out already: provision a new key).
std::optional<std::string> next_auth_epoch(const std::string& path, std::uint16_t& epoch);

// The bytes the MAC covers (PROTOCOL.md §11.2); returns their number. `frame` must have
// len 1..8 (its last byte, the crc8, is not covered).
std::size_t mac_input(const CanFrame& frame, std::uint16_t planner_epoch,
                      std::uint16_t host_epoch, std::uint64_t counter,
                      std::array<std::uint8_t, kMaxMacInput>& out);
Mac frame_mac(const AuthKey& key, const CanFrame& frame, std::uint16_t planner_epoch,
              std::uint16_t host_epoch, std::uint64_t counter);
// Constant-time comparison.
bool mac_equal(const Mac& a, const Mac& b);

}  // namespace rig::link
