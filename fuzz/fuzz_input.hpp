// FuzzInput: reads typed values off the fuzzer's bytes; past the end everything reads as
// zero, so a harness never needs to check lengths (and short inputs stay meaningful).
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

namespace rig::fuzz {

class FuzzInput {
 public:
  FuzzInput(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  bool empty() const { return pos_ >= size_; }
  std::size_t remaining() const { return pos_ < size_ ? size_ - pos_ : 0; }
  std::uint8_t u8() { return pos_ < size_ ? data_[pos_++] : 0; }
  std::uint16_t u16() { return static_cast<std::uint16_t>(u8() | u8() << 8); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(u16() | static_cast<std::uint32_t>(u16()) << 16); }
  // The rest of the input as text.
  std::string_view rest() {
    const std::string_view s(reinterpret_cast<const char*>(data_) + pos_, remaining());
    pos_ = size_;
    return s;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

// A broken invariant: print why and abort, so libFuzzer keeps the input as a crash.
[[noreturn]] inline void violated(const char* what) {
  std::fprintf(stderr, "fuzz invariant violated: %s\n", what);
  std::abort();
}
#define RIG_FUZZ_CHECK(cond) \
  do {                       \
    if (!(cond)) ::rig::fuzz::violated(#cond); \
  } while (0)

}  // namespace rig::fuzz
