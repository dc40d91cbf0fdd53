#include "link/candump_log.hpp"

#include "link/hex_digits.hpp"

#include <ctime>

namespace rig::link {

namespace {

constexpr std::uint32_t kErrFlag = 0x20000000u;  // CAN_ERR_FLAG
constexpr std::uint32_t kEffMask = 0x1FFFFFFFu;  // CAN_EFF_MASK (= CAN_ERR_MASK)
constexpr std::uint32_t kSffMask = 0x7FFu;
constexpr std::size_t kIfNameMax = 15;  // IFNAMSIZ - 1

constexpr const char* kHex = hex::kUpperDigits;
constexpr auto hex_value = hex::digit_value;

bool is_blank(char c) { return c == ' ' || c == '\t'; }

// Bounded writer into a caller's buffer; ok() false once anything did not fit.
class LineWriter {
 public:
  explicit LineWriter(std::span<char> out) : out_(out) {}
  void put(char c) {
    if (pos_ + 1 < out_.size()) {
      out_[pos_++] = c;
    } else {
      overflow_ = true;
    }
  }
  void put(std::string_view s) {
    for (char c : s) put(c);
  }
  void put_hex(std::uint32_t value, int digits) {
    for (int i = digits - 1; i >= 0; --i) put(kHex[(value >> (4 * i)) & 0xF]);
  }
  void put_decimal(std::uint64_t value, int min_digits) {
    char tmp[20];
    int n = 0;
    do {
      tmp[n++] = static_cast<char>('0' + value % 10);
      value /= 10;
    } while (value != 0);
    for (int i = n; i < min_digits; ++i) put('0');
    while (n > 0) put(tmp[--n]);
  }
  std::size_t finish() {
    if (overflow_ || out_.empty()) return 0;
    out_[pos_] = '\0';
    return pos_;
  }

 private:
  std::span<char> out_;
  std::size_t pos_ = 0;
  bool overflow_ = false;
};

}  // namespace

std::uint64_t realtime_now_us() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000u +
         static_cast<std::uint64_t>(ts.tv_nsec) / 1000u;
}

// The first byte of `name` that an interface name cannot hold (NUL, a control byte, a
// blank, DEL or beyond ASCII: candump writes names as text, and a reader splits on blanks),
// or npos.
std::size_t bad_interface_byte(std::string_view name) {
  for (std::size_t i = 0; i < name.size(); ++i) {
    const auto c = static_cast<unsigned char>(name[i]);
    if (c <= 0x20 || c >= 0x7F) return i;
  }
  return std::string_view::npos;
}

std::size_t format_candump_line(const CandumpRecord& record, std::span<char> out,
                                bool write_direction) {
  if (record.interface.empty() || record.interface.size() > kIfNameMax ||
      bad_interface_byte(record.interface) != std::string_view::npos)
    return 0;
  const CanFrame& f = record.frame;
  LineWriter w(out);
  w.put('(');
  w.put_decimal(record.timestamp_us / 1000000u, 10);
  w.put('.');
  w.put_decimal(record.timestamp_us % 1000000u, 6);
  w.put(") ");
  w.put(record.interface);
  w.put(' ');
  if (f.error) {
    w.put_hex((f.id & kEffMask) | kErrFlag, 8);
  } else if (f.extended) {
    w.put_hex(f.id & kEffMask, 8);
  } else {
    w.put_hex(f.id & kSffMask, 3);
  }
  w.put('#');
  if (f.fd) {  // candump -L: id##F data, F = the flags digit (BRS 1, ESI 2)
    w.put('#');
    w.put(kHex[f.fd_flags & 0xF]);
  }
  const std::uint8_t len = f.len > (f.fd ? kFdMaxLen : kClassicMaxLen) ? (f.fd ? kFdMaxLen : kClassicMaxLen) : f.len;
  if (f.remote && !f.error && !f.fd) {
    w.put('R');
    if (len != 0) w.put(kHex[len]);
  } else {
    for (std::uint8_t i = 0; i < len; ++i) w.put_hex(f.data[i], 2);
  }
  if (write_direction && record.direction != FrameDirection::Unknown) {
    w.put(record.direction == FrameDirection::Sent ? " T" : " R");
  }
  w.put('\n');
  return w.finish();
}

std::string to_candump_line(const CandumpRecord& record, bool write_direction) {
  char buf[kCandumpLineMax];
  const std::size_t n = format_candump_line(record, buf, write_direction);
  return std::string(buf, n);
}

std::optional<CandumpRecord> parse_candump_line(std::string_view line, CandumpParseError& error) {
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.remove_suffix(1);
  std::size_t i = 0;
  auto fail = [&](std::size_t at, std::string_view message) -> std::optional<CandumpRecord> {
    error.column = static_cast<int>(at) + 1;
    error.message = message;
    return std::nullopt;
  };
  auto at_end = [&] { return i >= line.size(); };

  while (!at_end() && is_blank(line[i])) ++i;
  if (at_end()) return fail(i, "empty line");

  CandumpRecord rec;
  // "(seconds.fraction)"
  if (line[i] != '(') return fail(i, "expected '(' starting the timestamp");
  ++i;
  std::uint64_t seconds = 0;
  const std::size_t sec_start = i;
  while (!at_end() && line[i] >= '0' && line[i] <= '9') {
    if (i - sec_start >= 19) return fail(i, "timestamp seconds too long");
    seconds = seconds * 10 + static_cast<std::uint64_t>(line[i] - '0');
    ++i;
  }
  if (i == sec_start) return fail(i, "expected timestamp seconds (decimal digits)");
  if (at_end() || line[i] != '.') return fail(i, "expected '.' in the timestamp");
  ++i;
  std::uint64_t micros = 0;
  int frac_digits = 0;
  const std::size_t frac_start = i;
  while (!at_end() && line[i] >= '0' && line[i] <= '9') {
    if (frac_digits == 9) return fail(i, "timestamp has more than 9 decimals");
    if (frac_digits < 6) micros = micros * 10 + static_cast<std::uint64_t>(line[i] - '0');
    ++frac_digits;
    ++i;
  }
  if (i == frac_start) return fail(i, "expected timestamp decimals");
  for (int d = frac_digits; d < 6; ++d) micros *= 10;
  if (at_end() || line[i] != ')') return fail(i, "expected ')' closing the timestamp");
  ++i;
  // 19 digits fit 64 bits of seconds, not of microseconds: refuse what would wrap.
  constexpr std::uint64_t kMaxMicros = UINT64_MAX;
  if (seconds > (kMaxMicros - micros) / 1000000u)
    return fail(sec_start, "timestamp beyond 64-bit microseconds");
  rec.timestamp_us = seconds * 1000000u + micros;

  // interface
  if (at_end() || !is_blank(line[i])) return fail(i, "expected a blank before the interface");
  while (!at_end() && is_blank(line[i])) ++i;
  const std::size_t if_start = i;
  while (!at_end() && !is_blank(line[i])) ++i;
  if (i == if_start) return fail(i, "expected an interface name");
  if (i - if_start > kIfNameMax) return fail(if_start, "interface name longer than 15 characters");
  rec.interface = line.substr(if_start, i - if_start);
  if (const std::size_t bad = bad_interface_byte(rec.interface); bad != std::string_view::npos)
    return fail(if_start + bad, "interface name holds a control or non-ASCII byte");
  if (at_end()) return fail(i, "expected a frame after the interface");
  while (!at_end() && is_blank(line[i])) ++i;

  // id
  const std::size_t id_start = i;
  std::uint32_t id = 0;
  while (!at_end() && hex_value(line[i]) >= 0) {
    if (i - id_start >= 8) return fail(i, "id longer than 8 hex digits");
    id = (id << 4) | static_cast<std::uint32_t>(hex_value(line[i]));
    ++i;
  }
  const std::size_t id_digits = i - id_start;
  if (at_end() || line[i] != '#') {
    if (id_digits == 0) return fail(i, "expected a hex CAN id");
    return fail(i, "expected '#' after the CAN id");
  }
  CanFrame& f = rec.frame;
  if (id_digits == 3) {
    if (id > kSffMask) return fail(id_start, "11-bit id above 7FF");
    f.id = id;
  } else if (id_digits == 8) {
    if (id & kErrFlag) {
      f.error = true;
      f.id = id & kEffMask;
    } else if (id > kEffMask) {
      return fail(id_start, "29-bit id above 1FFFFFFF");
    } else {
      f.extended = true;
      f.id = id;
    }
  } else {
    return fail(id_start, "CAN id must be 3 hex digits (11-bit) or 8 (29-bit)");
  }
  ++i;  // '#'

  // data
  if (!at_end() && line[i] == '#') {  // CAN FD: ##F, F one hex digit of flags
    if (f.error) return fail(i, "an error frame cannot be a CAN FD frame");
    ++i;
    const int flags = at_end() ? -1 : hex_value(line[i]);
    if (flags < 0) return fail(i, "CAN FD frame: expected one hex flags digit after '##'");
    f.fd = true;
    f.fd_flags = static_cast<std::uint8_t>(flags);
    ++i;
  }
  if (!f.fd && !at_end() && (line[i] == 'R' || line[i] == 'r')) {
    if (f.error) return fail(i, "an error frame cannot be a remote frame");
    f.remote = true;
    ++i;
    if (!at_end() && !is_blank(line[i])) {
      const int len = hex_value(line[i]);
      if (len < 0 || len > 8) return fail(i, "remote frame length must be one digit 0..8");
      f.len = static_cast<std::uint8_t>(len);
      ++i;
    }
  } else {
    while (!at_end() && !is_blank(line[i])) {
      const int hi = hex_value(line[i]);
      if (hi < 0) return fail(i, "expected a hex data digit");
      if (i + 1 >= line.size() || is_blank(line[i + 1])) {
        return fail(i, "odd number of data hex digits");
      }
      const int lo = hex_value(line[i + 1]);
      if (lo < 0) return fail(i + 1, "expected a hex data digit");
      if (f.len == (f.fd ? kFdMaxLen : kClassicMaxLen))
        return fail(i, f.fd ? "more than 64 data bytes in a CAN FD frame" : "more than 8 data bytes in a classic CAN frame");
      f.data[f.len++] = static_cast<std::uint8_t>(hi << 4 | lo);
      i += 2;
    }
    if (f.fd && !fd_len_ok(f.len)) return fail(i, "CAN FD frame: data length is not one of 0..8, 12, 16, 20, 24, 32, 48, 64");
  }
  f.timestamp_us = rec.timestamp_us;

  // optional direction, then nothing
  if (!at_end() && !is_blank(line[i])) return fail(i, "unexpected character in the frame");
  while (!at_end() && is_blank(line[i])) ++i;
  if (!at_end() && (i + 1 == line.size() || is_blank(line[i + 1]))) {
    const char d = line[i];
    if (d == 'R' || d == 'r' || d == 'T' || d == 't') {
      rec.direction = (d == 'T' || d == 't') ? FrameDirection::Sent : FrameDirection::Received;
      ++i;
      while (!at_end() && is_blank(line[i])) ++i;
    }
  }
  if (!at_end()) return fail(i, "unexpected text after the frame (only R or T may follow)");
  return rec;
}

CandumpReader::CandumpReader(std::istream& in, std::string source_name)
    : in_(in), source_(std::move(source_name)) {}

bool CandumpReader::next(CandumpRecord& record) {
  error_.clear();
  while (std::getline(in_, line_)) {
    ++line_number_;
    bool blank = true;
    for (char c : line_) {
      if (!is_blank(c) && c != '\r') {
        blank = false;
        break;
      }
    }
    if (blank) continue;
    CandumpParseError e;
    if (auto rec = parse_candump_line(line_, e)) {
      record = *rec;
      return true;
    }
    error_ = source_ + ":" + std::to_string(line_number_) + ":" + std::to_string(e.column) + ": " +
             std::string(e.message);
    return false;
  }
  return false;
}

CandumpRecorder::CandumpRecorder(std::FILE* out, std::string interface, bool write_direction)
    : out_(out), interface_(std::move(interface)), write_direction_(write_direction) {}

void CandumpRecorder::record(const CanFrame& frame, FrameDirection direction) {
  CandumpRecord rec;
  rec.timestamp_us = frame.timestamp_us != 0 ? frame.timestamp_us : realtime_now_us();
  rec.interface = interface_;
  rec.frame = frame;
  rec.direction = direction;
  char buf[kCandumpLineMax];
  const std::size_t n = format_candump_line(rec, buf, write_direction_);
  if (n != 0 && std::fwrite(buf, 1, n, out_) == n) ++lines_;
}

void CandumpRecorder::flush() { std::fflush(out_); }

SendResult RecordingTransport::send(const CanFrame& frame) {
  const SendResult r = inner_.send(frame);
  if (r == SendResult::Sent) {
    CanFrame stamped = frame;
    stamped.timestamp_us = realtime_now_us();
    recorder_.record(stamped, FrameDirection::Sent);
  }
  return r;
}

bool RecordingTransport::receive(CanFrame& out) {
  if (!inner_.receive(out)) return false;
  recorder_.record(out, FrameDirection::Received);
  return true;
}

}  // namespace rig::link
