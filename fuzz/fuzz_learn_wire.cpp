// fuzz_learn_wire: the payload decoders of the learning messages (link/learn_wire.cpp,
// PROTOCOL.md §13) on arbitrary bytes, as LearnAssign and as LearnReport.
// Oracle: a refusal says why; an accepted payload re-encodes to the same bytes.
#include <cstring>

#include "fuzz/fuzz_input.hpp"
#include "link/learn_wire.hpp"

using namespace rig::link;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > kMaxLargeMessage) return 0;  // the session never delivers more
  const std::span<const std::uint8_t> bytes(data, size);
  LearnBuffer again;
  LearnAssign a;
  if (decode_learn_assign(bytes, a).empty()) {
    const std::size_t n = encode_learn_assign(a, again);
    RIG_FUZZ_CHECK(n == size && std::memcmp(again.data(), data, size) == 0);
  } else {
    RIG_FUZZ_CHECK(!decode_learn_assign(bytes, a).empty());
  }
  LearnReport r;
  if (decode_learn_report(bytes, r).empty()) {
    const std::size_t n = encode_learn_report(r, again);
    RIG_FUZZ_CHECK(n == size && std::memcmp(again.data(), data, size) == 0);
  }
  return 0;
}
