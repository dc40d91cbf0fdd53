// fuzz_candump: CandumpReader over arbitrary text (the whole log path a tool reads).
// Oracles: the timestamp equals the line's "(S.F)" computed here in 128 bits (so a silent
// 64-bit wrap shows); every record formats (format_candump_line) and parses back to the
// same timestamp, frame (classic or CAN FD, with its flags) and direction; an error names "source:line:col: message".
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz/fuzz_input.hpp"
#include "link/candump_log.hpp"

using namespace rig::link;

namespace {
__extension__ typedef __int128 i128;  // GCC and clang; -Wpedantic-clean

// "(digits.digits)" after leading blanks, as microseconds in 128 bits (decimals past 6
// truncated); -1 when the line does not start so.
i128 timestamp_oracle(std::string_view line) {
  std::size_t i = line.find_first_not_of(" \t");
  if (i == std::string_view::npos || line[i] != '(') return -1;
  i128 sec = 0, frac = 0;
  int digits = 0;
  for (++i; i < line.size() && line[i] >= '0' && line[i] <= '9'; ++i) sec = sec * 10 + (line[i] - '0');
  if (i >= line.size() || line[i] != '.') return -1;
  for (++i; i < line.size() && line[i] >= '0' && line[i] <= '9'; ++i)
    if (digits < 6) { frac = frac * 10 + (line[i] - '0'); ++digits; }
  for (; digits < 6; ++digits) frac *= 10;
  return sec * 1000000 + frac;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string all(reinterpret_cast<const char*>(data), size);
  std::vector<std::string_view> lines;
  for (std::size_t pos = 0; pos <= all.size();) {
    std::size_t eol = all.find('\n', pos);
    if (eol == std::string::npos) eol = all.size();
    lines.push_back(std::string_view(all).substr(pos, eol - pos));
    pos = eol + 1;
  }
  std::istringstream text(all);
  CandumpReader reader(text, "fuzz.log");
  CandumpRecord rec;
  for (int n = 0; n < 10000; ++n) {
    if (!reader.next(rec)) {
      if (reader.error().empty()) break;
      RIG_FUZZ_CHECK(reader.error().rfind("fuzz.log:" + std::to_string(reader.line_number()) + ":", 0) == 0);
      continue;  // the reader goes on after a bad line
    }
    // A classic frame holds 0..8 bytes; a CAN FD frame one of the FD lengths up to 64.
    RIG_FUZZ_CHECK(rec.frame.fd ? (rec.frame.len <= kFdMaxLen && fd_len_ok(rec.frame.len))
                                : rec.frame.len <= kClassicMaxLen);
    RIG_FUZZ_CHECK(rec.frame.timestamp_us == rec.timestamp_us);
    const int at = reader.line_number() - 1;
    if (at >= 0 && static_cast<std::size_t>(at) < lines.size())
      RIG_FUZZ_CHECK(timestamp_oracle(lines[static_cast<std::size_t>(at)]) == static_cast<i128>(rec.timestamp_us));
    char line[kCandumpLineMax];
    const std::size_t len = format_candump_line(rec, line, true);
    RIG_FUZZ_CHECK(len > 0);
    // The text it wrote is what it says: one line of printable ASCII, NUL-terminated.
    RIG_FUZZ_CHECK(std::strlen(line) == len && line[len - 1] == '\n');
    for (std::size_t k = 0; k + 1 < len; ++k)
      RIG_FUZZ_CHECK(static_cast<unsigned char>(line[k]) >= 0x20 && static_cast<unsigned char>(line[k]) < 0x7F);
    CandumpParseError e;
    const auto back = parse_candump_line(std::string_view(line, len), e);
    RIG_FUZZ_CHECK(back.has_value());
    RIG_FUZZ_CHECK(back->timestamp_us == rec.timestamp_us && back->interface == rec.interface);
    RIG_FUZZ_CHECK(back->direction == rec.direction);
    const CanFrame &a = back->frame, &b = rec.frame;
    RIG_FUZZ_CHECK(a.id == b.id && a.extended == b.extended && a.remote == b.remote &&
                   a.error == b.error && a.len == b.len && a.fd == b.fd && a.fd_flags == b.fd_flags);
    if (!b.remote) RIG_FUZZ_CHECK(a.data == b.data);
  }
  return 0;
}
