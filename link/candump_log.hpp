// The `candump -L` log format, read and written (can-utils; canplayer and python-can's
// CanutilsLogReader read the same lines):
//
//   (1700000000.123456) vcan0 123#DEADBEEF        11-bit id: exactly 3 hex digits
//   (1700000000.123456) vcan0 1234ABCD#00         29-bit id: exactly 8 hex digits
//   (1700000000.123456) vcan0 123#R               remote frame; "123#R5" requests 5 bytes
//   (1700000000.123456) vcan0 20000080#0000...    error frame: 8 digits, CAN_ERR_FLAG set
//   (1700000000.123456) vcan0 123#DEADBEEF T      optional direction: R received, T sent
//
//   (1700000000.123456) vcan0 123##1DEADBEEF      CAN FD: "##" then one hex digit of flags
//                                                 (BRS 1, ESI 2), then the data
//
// Data is 0..8 bytes (CAN FD: 0..8, 12, 16, 20, 24, 32, 48 or 64) as contiguous hex pairs
// (either case when reading, upper case when written). Timestamps are written with 6
// decimals; 1..9 decimals are read.
//
// Memory: format_candump_line and parse_candump_line do not allocate (the record's
// interface is a view into the parsed line); CandumpRecorder writes one formatted line per
// frame through stdio with no allocation. Nothing here is thread-safe.
#pragma once

#include <cstdint>
#include <cstdio>
#include <istream>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "link/can_frame.hpp"

namespace rig::link {

enum class FrameDirection : std::uint8_t { Unknown, Received, Sent };

struct CandumpRecord {
  std::uint64_t timestamp_us = 0;  // [us since epoch]
  std::string_view interface;      // view: into the parsed line, or the caller's string
  CanFrame frame;                  // frame.timestamp_us == timestamp_us
  FrameDirection direction = FrameDirection::Unknown;
};

struct CandumpParseError {
  int column = 0;  // 1-based column of the offending character
  std::string_view message;  // static text
};

// Longest line format_candump_line writes: "(" 20 digits "." 6 ")" " " IFNAMSIZ-1 " "
// 8 "##F" 128 " T" "\n" plus NUL = 189, rounded up.
inline constexpr std::size_t kCandumpLineMax = 192;  // [bytes] (a CAN FD frame: 128 data digits)

// Writes one line (with '\n', NUL-terminated) into out; returns its length without NUL,
// or 0 when out is too small or the interface name is empty, longer than 15 characters or
// holds a byte outside printable ASCII (NUL, control bytes, blanks, DEL, >= 0x80).
// Error frames are written as candump does: 8 digits, id | CAN_ERR_FLAG.
std::size_t format_candump_line(const CandumpRecord& record, std::span<char> out,
                                bool write_direction = false);
std::string to_candump_line(const CandumpRecord& record, bool write_direction = false);

// Parses one line (without or with its trailing "\n"/"\r\n"). On failure returns nullopt
// and fills error. An empty or all-blank line is an error ("empty line"): readers skip
// blank lines before calling this.
std::optional<CandumpRecord> parse_candump_line(std::string_view line, CandumpParseError& error);

// Reads a whole log, line by line. next() skips blank lines; on a malformed line it returns
// false with error() = "source:line:col: message". Owns the current line's text, so the
// record's interface view is valid until the next call.
class CandumpReader {
 public:
  CandumpReader(std::istream& in, std::string source_name);
  // true: record filled. false: end of input (error() empty) or a malformed line.
  bool next(CandumpRecord& record);
  const std::string& error() const { return error_; }
  int line_number() const { return line_number_; }

 private:
  std::istream& in_;
  std::string source_;
  std::string line_;
  std::string error_;
  int line_number_ = 0;
};

// Appends candump -L lines for frames a host sends or receives, e.g. wrapped around its
// transport by RecordingTransport. Sent frames carry no kernel timestamp, so they are
// stamped with CLOCK_REALTIME at record time. The file stays owned by the caller when
// given as FILE*; flush() pushes stdio's buffer (call it at checkpoints, not per frame).
class CandumpRecorder {
 public:
  CandumpRecorder(std::FILE* out, std::string interface, bool write_direction = true);
  void record(const CanFrame& frame, FrameDirection direction);
  void flush();
  std::uint64_t lines_written() const { return lines_; }

 private:
  std::FILE* out_;
  std::string interface_;
  bool write_direction_;
  std::uint64_t lines_ = 0;
};

// A FrameTransport that forwards to another and records every frame the inner transport
// accepted (Sent) or delivered. Ownership: borrows both; they must outlive it.
class RecordingTransport final : public FrameTransport {
 public:
  RecordingTransport(FrameTransport& inner, CandumpRecorder& recorder)
      : inner_(inner), recorder_(recorder) {}
  SendResult send(const CanFrame& frame) override;
  bool receive(CanFrame& out) override;
  int fd() const override { return inner_.fd(); }

 private:
  FrameTransport& inner_;
  CandumpRecorder& recorder_;
};

std::uint64_t realtime_now_us();  // CLOCK_REALTIME [us since epoch]

}  // namespace rig::link
