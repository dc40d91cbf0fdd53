// equal_constant_time: compares a presented credential with the expected one in time that
// depends only on the expected one's length (no early exit on the first differing byte).
#pragma once

#include <string_view>

namespace rig::util {

inline bool equal_constant_time(std::string_view presented, std::string_view expected) {
  unsigned diff = presented.size() == expected.size() ? 0u : 1u;
  for (std::size_t i = 0; i < expected.size(); ++i)
    diff |= static_cast<unsigned>(static_cast<unsigned char>(expected[i]) ^
                                  static_cast<unsigned char>(i < presented.size() ? presented[i] : 0));
  return diff == 0;
}

}  // namespace rig::util
