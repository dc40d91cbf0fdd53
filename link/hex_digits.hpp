// Hex digits of the ASCII CAN formats (candump's log lines, slcan's lines): one place for
// both. Header-only, constexpr, no allocation.
#pragma once

namespace rig::link::hex {

inline constexpr char kUpperDigits[] = "0123456789ABCDEF";

// The value of one hex digit (either case), or -1 for any other character.
constexpr int digit_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace rig::link::hex
