// TextLine: one line of text formatted in a fixed buffer — integers, hexadecimal and
// fixed-point numbers, no printf and no heap (newlib's printf allocates, and its conversion
// of a double does too; the firmware links no heap). The control host's portable code
// (its log lines, the core image's diagnostics) and the firmware's report use it, so the
// same text comes out of the Linux build and the image, and the firmware's report can be
// compared with the Linux reference line by line. The methods are out of line
// (text_line.cpp): inlined, the report's long chains of calls cost several KB of flash.
// Copyable (a plain array): a diagnostic is returned by value.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace rig::util {

class TextLine {
 public:
  // Longest report line (a vision case's, about 260 characters) with room to spare; a
  // line that would not fit ends in '~' instead (visible, never a buffer overrun).
  static constexpr std::size_t kCapacity = 320;

  TextLine& str(std::string_view s);
  TextLine& num(std::int64_t v);
  TextLine& unum(std::uint64_t v);
  TextLine& hex(std::uint32_t v);
  // v with `decimals` (0..9) digits after the point, rounded half away from zero
  // ("0.12" for 0.1234567 and 2); "inf" / "-inf" beyond 9e18 units and for NaN.
  TextLine& fixed(double v, unsigned decimals);
  // v in millionths ("0.123457" for 0.1234567): fixed(v, 6).
  TextLine& micro(double v) { return fixed(v, 6); }
  // An integral v as an integer, any other as fixed(v, 6): a range's bounds and values.
  TextLine& real(double v);
  // The float's IEEE-754 bits, for an exact comparison.
  TextLine& bits(float v);
  // " k=": the start of a field.
  TextLine& key(std::string_view k);

  std::string_view view() const { return {buf_, n_}; }
  bool empty() const { return n_ == 0; }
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

}  // namespace rig::util
