#include "link/slcan.hpp"

#include "link/hex_digits.hpp"

namespace rig::link {

namespace {

constexpr char kCr = '\r';
constexpr char kBel = '\a';
constexpr std::uint32_t kStandardIdMax = 0x7FF;
constexpr std::uint32_t kExtendedIdMax = 0x1FFFFFFF;
constexpr std::size_t kStandardIdDigits = 3;
constexpr std::size_t kExtendedIdDigits = 8;
constexpr int kBitrateIndexCount = 9;
constexpr int kCustomBitrate = -2;
constexpr const char* kHexDigits = hex::kUpperDigits;
constexpr auto hex_value = hex::digit_value;

// The value of `digits` hex digits at the front of `s`; false if one is not a hex digit.
bool parse_hex(std::string_view s, std::size_t digits, std::uint32_t& out) {
  if (s.size() < digits) return false;
  out = 0;
  for (std::size_t i = 0; i < digits; ++i) {
    const int v = hex_value(s[i]);
    if (v < 0) return false;
    out = out << 4 | static_cast<std::uint32_t>(v);
  }
  return true;
}

void put_hex(char*& p, std::uint32_t value, std::size_t digits) {
  for (std::size_t i = digits; i-- > 0;) *p++ = kHexDigits[(value >> (4 * i)) & 0xF];
}

}  // namespace

std::size_t slcan_format(const CanFrame& f, std::span<char, kSlcanMaxLine> out) {
  if (f.fd || f.error || f.len > kClassicMaxLen) return 0;
  if (f.id > (f.extended ? kExtendedIdMax : kStandardIdMax)) return 0;
  char* p = out.data();
  *p++ = f.remote ? (f.extended ? 'R' : 'r') : (f.extended ? 'T' : 't');
  put_hex(p, f.id, f.extended ? kExtendedIdDigits : kStandardIdDigits);
  *p++ = static_cast<char>('0' + f.len);
  if (!f.remote)
    for (std::size_t i = 0; i < f.len; ++i) put_hex(p, f.data[i], 2);
  *p++ = kCr;
  return static_cast<std::size_t>(p - out.data());
}

const char* slcan_parse_frame(std::string_view line, CanFrame& out) {
  if (line.empty()) return "empty line";
  const char kind = line[0];
  if (kind != 't' && kind != 'T' && kind != 'r' && kind != 'R') return "not a frame command";
  CanFrame f;
  f.extended = kind == 'T' || kind == 'R';
  f.remote = kind == 'r' || kind == 'R';
  const std::size_t id_digits = f.extended ? kExtendedIdDigits : kStandardIdDigits;
  std::string_view rest = line.substr(1);
  if (!parse_hex(rest, id_digits, f.id)) return "id: not enough hex digits";
  if (f.id > (f.extended ? kExtendedIdMax : kStandardIdMax)) return "id out of range";
  rest.remove_prefix(id_digits);
  if (rest.empty() || rest[0] < '0' || rest[0] > '8') return "DLC: not a digit 0..8";
  f.len = static_cast<std::uint8_t>(rest[0] - '0');
  rest.remove_prefix(1);
  const std::size_t data_digits = f.remote ? 0 : 2u * f.len;
  if (rest.size() != data_digits) return "data: not two hex digits per byte of the DLC";
  for (std::size_t i = 0; i < data_digits / 2; ++i) {
    std::uint32_t byte = 0;
    if (!parse_hex(rest.substr(2 * i), 2, byte)) return "data: not a hex digit";
    f.data[i] = static_cast<std::uint8_t>(byte);
  }
  out = f;
  return nullptr;
}

std::uint32_t SlcanAdapter::bitrate_of_index(int index) {
  constexpr std::uint32_t kRates[kBitrateIndexCount] = {10'000,  20'000,  50'000,  100'000, 125'000,
                                                        250'000, 500'000, 800'000, 1'000'000};
  return index >= 0 && index < kBitrateIndexCount ? kRates[index] : 0;
}

void SlcanAdapter::feed(std::span<const char> bytes, SlcanPeer& peer) {
  for (const char c : bytes) {
    if (c == '\n') continue;
    if (c != kCr) {
      if (line_len_ < kSlcanLineCapacity) {
        line_[line_len_++] = c;
      } else {
        overflowed_ = true;
      }
      continue;
    }
    if (overflowed_) {
      ++counters_.lines;
      ++counters_.overlong;
      refuse(peer);
    } else if (line_len_ > 0) {
      ++counters_.lines;
      take_line({line_, line_len_}, peer);
    }
    line_len_ = 0;
    overflowed_ = false;
  }
}

void SlcanAdapter::refuse(SlcanPeer& peer) {
  ++counters_.refused;
  peer.slcan_reply({&kBel, 1});
}

void SlcanAdapter::take_line(std::string_view line, SlcanPeer& peer) {
  const std::string_view done{&kCr, 1};
  const char cmd = line[0];
  const std::string_view arg = line.substr(1);
  switch (cmd) {
    case 'S':
      if (open_ || arg.size() != 1 || bitrate_of_index(arg[0] - '0') == 0) return refuse(peer);
      bitrate_index_ = arg[0] - '0';
      return peer.slcan_reply(done);
    case 's': {
      std::uint32_t btr = 0;
      if (open_ || arg.size() != 4 || !parse_hex(arg, 4, btr)) return refuse(peer);
      bitrate_index_ = kCustomBitrate;
      return peer.slcan_reply(done);
    }
    case 'O':
    case 'L':
      if (open_ || !arg.empty()) return refuse(peer);
      open_ = true;
      listen_only_ = cmd == 'L';
      return peer.slcan_reply(done);
    case 'C':
      // Closing a closed channel is not an error: slcand and the kernel send C first.
      if (!arg.empty()) return refuse(peer);
      open_ = false;
      listen_only_ = false;
      return peer.slcan_reply(done);
    case 't':
    case 'T':
    case 'r':
    case 'R': {
      CanFrame f;
      if (!open_ || listen_only_ || slcan_parse_frame(line, f) != nullptr) return refuse(peer);
      ++counters_.frames;
      peer.slcan_transmit(f);
      return peer.slcan_reply(cmd == 't' || cmd == 'r' ? "z\r" : "Z\r");
    }
    case 'F':
      if (!arg.empty()) return refuse(peer);
      return peer.slcan_reply("F00\r");  // no error flag: no FIFO overrun, no bus error
    case 'V':
      if (!arg.empty()) return refuse(peer);
      return peer.slcan_reply("V0100\r");  // hardware 0.1, software 0.0
    case 'N':
      if (!arg.empty()) return refuse(peer);
      return peer.slcan_reply("NRIG1\r");
    case 'Z':
      if (arg != "0") return refuse(peer);  // no timestamps to switch on
      return peer.slcan_reply(done);
    case 'M':
      if (arg != "00000000") return refuse(peer);  // only "accept all": no filter is kept
      return peer.slcan_reply(done);
    case 'm':
      if (arg != "FFFFFFFF" && arg != "ffffffff") return refuse(peer);
      return peer.slcan_reply(done);
    default:
      return refuse(peer);
  }
}

}  // namespace rig::link
