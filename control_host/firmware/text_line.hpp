// TextLine: one line of the firmware's report, formatted in a fixed buffer — integers,
// hexadecimal and fixed-point numbers, no printf (newlib's printf allocates, and its
// conversion of a double does too; the firmware links no heap). The Linux reference
// program formats with the same class, so the two outputs can be compared line by line.
// The methods are out of line (text_line.cpp): inlined, the report's long chains of
// calls cost several KB of flash.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace rig::firmware {

class TextLine {
 public:
  // Longest report line (a vision case's, about 260 characters) with room to spare; a
  // line that would not fit ends in '~' instead (visible, never a buffer overrun).
  static constexpr std::size_t kCapacity = 320;

  TextLine& str(std::string_view s);
  TextLine& num(std::int64_t v);
  TextLine& unum(std::uint64_t v);
  TextLine& hex(std::uint32_t v);
  // v in millionths, rounded half away from zero ("0.123457" for 0.1234567).
  TextLine& micro(double v);
  // The float's IEEE-754 bits, for an exact comparison.
  TextLine& bits(float v);
  // " k=": the start of a field.
  TextLine& key(std::string_view k);

  std::string_view view() const { return {buf_, n_}; }
  void clear() {
    n_ = 0;
    overflowed_ = false;
  }

 private:
  void put(char c);
  char buf_[kCapacity];
  std::size_t n_ = 0;
  bool overflowed_ = false;
};

}  // namespace rig::firmware
