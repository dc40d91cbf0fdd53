#include "link/crc.hpp"

namespace rig::link {

std::uint8_t crc8_update(std::uint8_t state, std::span<const std::uint8_t> bytes) {
  for (std::uint8_t b : bytes) {
    state ^= b;
    for (int i = 0; i < 8; ++i)
      state = (state & 0x80) ? static_cast<std::uint8_t>((state << 1) ^ 0x2F)
                             : static_cast<std::uint8_t>(state << 1);
  }
  return state;
}

std::uint8_t crc8(std::span<const std::uint8_t> bytes) {
  return crc8_final(crc8_update(kCrc8Init, bytes));
}

std::uint16_t crc16_update(std::uint16_t state, std::span<const std::uint8_t> bytes) {
  for (std::uint8_t b : bytes) {
    state ^= static_cast<std::uint16_t>(b << 8);
    for (int i = 0; i < 8; ++i)
      state = (state & 0x8000) ? static_cast<std::uint16_t>((state << 1) ^ 0x1021)
                               : static_cast<std::uint16_t>(state << 1);
  }
  return state;
}

std::uint16_t crc16(std::span<const std::uint8_t> bytes) {
  return crc16_update(kCrc16Init, bytes);
}

}  // namespace rig::link
