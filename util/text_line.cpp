#include "util/text_line.hpp"

#include <cstring>

namespace rig::util {

void TextLine::put(char c) {
  if (overflowed_) return;
  if (n_ + 1 >= kCapacity) {
    buf_[n_++] = '~';
    overflowed_ = true;
    return;
  }
  buf_[n_++] = c;
}

TextLine& TextLine::str(std::string_view s) {
  for (char c : s) put(c);
  return *this;
}

TextLine& TextLine::key(std::string_view k) { return str(" ").str(k).str("="); }

TextLine& TextLine::num(std::int64_t v) {
  if (v < 0) {
    put('-');
    return unum(static_cast<std::uint64_t>(-(v + 1)) + 1);
  }
  return unum(static_cast<std::uint64_t>(v));
}

TextLine& TextLine::unum(std::uint64_t v) {
  char d[20];
  int n = 0;
  do {
    d[n++] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v != 0);
  while (n > 0) put(d[--n]);
  return *this;
}

TextLine& TextLine::hex(std::uint32_t v) {
  static constexpr char kDigits[] = "0123456789abcdef";
  str("0x");
  for (int shift = 28; shift >= 0; shift -= 4) put(kDigits[(v >> shift) & 0xF]);
  return *this;
}

TextLine& TextLine::fixed(double v, unsigned decimals) {
  if (decimals > 9) decimals = 9;
  std::uint64_t scale = 1;
  for (unsigned i = 0; i < decimals; ++i) scale *= 10;
  const bool negative = v < 0.0;
  const double a = (negative ? -v : v) * static_cast<double>(scale) + 0.5;
  if (!(a < 9.0e18)) return str(negative ? "-inf" : "inf");  // NaN lands here as well
  const auto u = static_cast<std::uint64_t>(a);
  if (negative && u != 0) put('-');
  unum(u / scale);
  if (decimals == 0) return *this;
  put('.');
  char d[9];
  std::uint64_t f = u % scale;
  for (int i = static_cast<int>(decimals) - 1; i >= 0; --i) {
    d[i] = static_cast<char>('0' + f % 10);
    f /= 10;
  }
  for (unsigned i = 0; i < decimals; ++i) put(d[i]);
  return *this;
}

TextLine& TextLine::real(double v) {
  if (v >= -9.0e18 && v <= 9.0e18 && static_cast<double>(static_cast<std::int64_t>(v)) == v)
    return num(static_cast<std::int64_t>(v));
  return fixed(v, 6);
}

TextLine& TextLine::bits(float v) {
  std::uint32_t b;
  static_assert(sizeof b == sizeof v);
  std::memcpy(&b, &v, sizeof b);
  return hex(b);
}

}  // namespace rig::util
