// crc: the two checksums of the link protocol (PROTOCOL.md §3).
//
//   crc8  CRC-8/AUTOSAR: poly 0x2F, init 0xFF, no reflection, xorout 0xFF; check("123456789")
//         = 0xDF. Hamming distance 4 (every 1-, 2- and 3-bit error detected) for the at most
//         72 bits it covers per frame (LinkCrc.DetectsEveryOneTwoAndThreeBitError in
//         link/tests/codec_test.cpp proves it exhaustively for our frame lengths).
//         One byte in every rig frame: virtual CAN has no bus CRC, so the protocol checks
//         integrity itself.
//   crc16 CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection, xorout 0; check = 0x29B1.
//         Over the whole payload of a segmented (large) message, as in Cyphal/CAN.
//
// Both are pure, O(n), table-free (n is at most a few KiB) and allocation-free.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace rig::link {

constexpr std::uint8_t kCrc8Init = 0xFF;
constexpr std::uint16_t kCrc16Init = 0xFFFF;

// Incremental form: crc8_update(state, bytes) ... crc8_final(state).
std::uint8_t crc8_update(std::uint8_t state, std::span<const std::uint8_t> bytes);
constexpr std::uint8_t crc8_final(std::uint8_t state) { return state ^ 0xFF; }
std::uint8_t crc8(std::span<const std::uint8_t> bytes);

std::uint16_t crc16_update(std::uint16_t state, std::span<const std::uint8_t> bytes);
std::uint16_t crc16(std::span<const std::uint8_t> bytes);

}  // namespace rig::link
