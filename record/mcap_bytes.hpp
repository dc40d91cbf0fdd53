// mcap_bytes: MCAP's primitive encodings (little-endian integers, uint32-prefixed strings
// and byte arrays, uint32-byte-length-prefixed maps), shared by the writer and the reader.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include <zlib.h>

namespace rig::record {

// Appends to a byte vector; the building block of every record.
struct Bytes {
  std::vector<std::uint8_t> v;
  template <typename T> void le(T value, int bytes = sizeof(T)) {
    for (int i = 0; i < bytes; ++i) v.push_back(static_cast<std::uint8_t>(value >> (8 * i)));
  }
  void u8(std::uint8_t x) { v.push_back(x); }
  void u16(std::uint16_t x) { le(x); }
  void u32(std::uint32_t x) { le(x); }
  void u64(std::uint64_t x) { le(x); }
  void raw(std::span<const std::uint8_t> b) { v.insert(v.end(), b.begin(), b.end()); }
  void raw(std::string_view s) { v.insert(v.end(), s.begin(), s.end()); }
  void str(std::string_view s) { u32(static_cast<std::uint32_t>(s.size())); raw(s); }
  void bytes32(std::string_view s) { str(s); }  // Schema.data: uint32 length, then bytes
};

// One record: opcode, uint64 content length, content.
inline std::vector<std::uint8_t> mcap_record(std::uint8_t opcode, const Bytes& content) {
  Bytes r;
  r.u8(opcode);
  r.u64(content.v.size());
  r.raw(content.v);
  return std::move(r.v);
}

// zlib's CRC-32 (the one MCAP specifies), continued from `crc` (0 to start).
inline std::uint32_t crc32_of(std::span<const std::uint8_t> b, std::uint32_t crc = 0) {
  // zlib takes uInt lengths; records here are far below 4 GiB, chunks are bounded.
  return static_cast<std::uint32_t>(
      crc32(crc, b.data(), static_cast<uInt>(b.size())));
}

}  // namespace rig::record
