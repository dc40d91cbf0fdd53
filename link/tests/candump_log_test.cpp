#include "link/candump_log.hpp"

#include <gtest/gtest.h>

#include <time.h>

#include <array>
#include <cstdio>
#include <sstream>
#include <string>

namespace rig::link {
namespace {

CanFrame data_frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes,
                    bool extended = false) {
  CanFrame f;
  f.id = id;
  f.extended = extended;
  for (std::uint8_t b : bytes) f.data[f.len++] = b;
  return f;
}

CandumpRecord record_of(const CanFrame& f, std::uint64_t ts_us, std::string_view iface = "vcan0") {
  CandumpRecord r;
  r.timestamp_us = ts_us;
  r.interface = iface;
  r.frame = f;
  r.frame.timestamp_us = ts_us;
  return r;
}

CandumpRecord parse_ok(std::string_view line) {
  CandumpParseError e;
  auto r = parse_candump_line(line, e);
  EXPECT_TRUE(r.has_value()) << line << " -> col " << e.column << ": " << e.message;
  return r.value_or(CandumpRecord{});
}

CandumpParseError parse_fail(std::string_view line) {
  CandumpParseError e;
  auto r = parse_candump_line(line, e);
  EXPECT_FALSE(r.has_value()) << line;
  return e;
}

TEST(CandumpFormat, StandardDataFrameAsCandumpWritesIt) {
  // 1700000000.123456 s written with 6 decimals, id as 3 upper-case digits.
  const auto line =
      to_candump_line(record_of(data_frame(0x123, {0xDE, 0xAD, 0xBE, 0xEF}), 1700000000123456));
  EXPECT_EQ(line, "(1700000000.123456) vcan0 123#DEADBEEF\n");
}

TEST(CandumpFormat, ExtendedRemoteErrorAndEmptyFrames) {
  EXPECT_EQ(to_candump_line(record_of(data_frame(0x1ABCDE, {0x01}, true), 5)),
            "(0000000000.000005) vcan0 001ABCDE#01\n");
  CanFrame rtr;
  rtr.id = 0x7FF;
  rtr.remote = true;
  EXPECT_EQ(to_candump_line(record_of(rtr, 0)), "(0000000000.000000) vcan0 7FF#R\n");
  rtr.len = 5;
  EXPECT_EQ(to_candump_line(record_of(rtr, 0)), "(0000000000.000000) vcan0 7FF#R5\n");
  CanFrame err = data_frame(0x80, {0, 0, 0, 0, 0, 0, 0, 0});  // CAN_ERR_BUSERROR
  err.error = true;
  EXPECT_EQ(to_candump_line(record_of(err, 1)),
            "(0000000000.000001) vcan0 20000080#0000000000000000\n");
  EXPECT_EQ(to_candump_line(record_of(data_frame(0x000, {}), 0)),
            "(0000000000.000000) vcan0 000#\n");
}

TEST(CandumpFormat, DirectionSuffixOnlyWhenAsked) {
  auto r = record_of(data_frame(0x10, {0xAA}), 2000000);
  r.direction = FrameDirection::Sent;
  EXPECT_EQ(to_candump_line(r, true), "(0000000002.000000) vcan0 010#AA T\n");
  EXPECT_EQ(to_candump_line(r, false), "(0000000002.000000) vcan0 010#AA\n");
  r.direction = FrameDirection::Received;
  EXPECT_EQ(to_candump_line(r, true), "(0000000002.000000) vcan0 010#AA R\n");
}

TEST(CandumpFormat, RefusesTooSmallBufferAndLongInterface) {
  char small[10];
  EXPECT_EQ(format_candump_line(record_of(data_frame(0x1, {1, 2, 3}), 0), small), 0u);
  char big[kCandumpLineMax];
  EXPECT_EQ(format_candump_line(record_of(data_frame(0x1, {}), 0, "sixteen-chars-xx"), big), 0u);
  // The longest line fits the documented maximum.
  auto longest = record_of(data_frame(0x1FFFFFFF, {1, 2, 3, 4, 5, 6, 7, 8}, true),
                           UINT64_MAX, "fifteen-chars-x");
  longest.direction = FrameDirection::Sent;
  EXPECT_GT(format_candump_line(longest, big, true), 0u);
}

TEST(CandumpParse, ReadsWhatCandumpWrites) {
  const auto r = parse_ok("(1797265645.937466) vcan0 123#DEADBEEF");
  EXPECT_EQ(r.timestamp_us, 1797265645937466u);
  EXPECT_EQ(r.frame.timestamp_us, 1797265645937466u);
  EXPECT_EQ(r.interface, "vcan0");
  EXPECT_EQ(r.frame.id, 0x123u);
  EXPECT_FALSE(r.frame.extended);
  EXPECT_FALSE(r.frame.remote);
  EXPECT_FALSE(r.frame.error);
  ASSERT_EQ(r.frame.len, 4);
  EXPECT_EQ(r.frame.data[0], 0xDE);
  EXPECT_EQ(r.frame.data[3], 0xEF);
  EXPECT_EQ(r.direction, FrameDirection::Unknown);
}

TEST(CandumpParse, ExtendedIdIsEightDigitsEvenWhenSmall) {
  const auto r = parse_ok("(1.5) can0 00000123#00");
  EXPECT_TRUE(r.frame.extended);
  EXPECT_EQ(r.frame.id, 0x123u);
  EXPECT_EQ(r.timestamp_us, 1500000u);  // "1.5" s
}

TEST(CandumpParse, NineDecimalsTruncateToMicroseconds) {
  EXPECT_EQ(parse_ok("(10.123456789) vcan0 001#").timestamp_us, 10123456u);
}

TEST(CandumpParse, RemoteFramesWithAndWithoutLength) {
  auto r = parse_ok("(0.000000) vcan0 123#R");
  EXPECT_TRUE(r.frame.remote);
  EXPECT_EQ(r.frame.len, 0);
  r = parse_ok("(0.000000) vcan0 123#r8");
  EXPECT_TRUE(r.frame.remote);
  EXPECT_EQ(r.frame.len, 8);
}

TEST(CandumpParse, ErrorFrameHasErrFlagInEightDigitId) {
  const auto r = parse_ok("(0.000000) vcan0 20000004#0004000000000000");
  EXPECT_TRUE(r.frame.error);
  EXPECT_FALSE(r.frame.extended);
  EXPECT_EQ(r.frame.id, 0x4u);  // CAN_ERR_CRTL
  EXPECT_EQ(r.frame.data[1], 0x04);
}

TEST(CandumpParse, DirectionSuffixAndLowerCaseHex) {
  auto r = parse_ok("(0.1) vxcan1 7ff#deadbeef T\r\n");
  EXPECT_EQ(r.direction, FrameDirection::Sent);
  EXPECT_EQ(r.frame.id, 0x7FFu);
  EXPECT_EQ(r.frame.data[0], 0xDE);
  EXPECT_EQ(parse_ok("(0.1) vcan0 123#R R").direction, FrameDirection::Received);
  EXPECT_TRUE(parse_ok("(0.1) vcan0 123#R R").frame.remote);
}

// Issue 32 (an independent fuzz run): the interface name was any run of non-blank bytes,
// NUL and control bytes included, and the line written from such a record was shorter by
// strlen than by its length. Both ends now refuse what a name cannot hold.
TEST(CandumpParse, AnInterfaceNameHoldsPrintableAsciiOnly) {
  using namespace std::string_view_literals;
  for (const auto& [line, column] : {std::pair{"(1.0) vc\0n0 123#"sv, 9}, std::pair{"(1.0) vcan\x01 123#"sv, 11},
                                     std::pair{"(1.0) \x7f 123#"sv, 7}, std::pair{"(1.0) can\xc3\xa9 123#"sv, 10}}) {
    const CandumpParseError e = parse_fail(line);
    EXPECT_EQ(e.column, column);
    EXPECT_NE(std::string(e.message).find("interface name holds"), std::string::npos) << e.message;
  }
  for (std::string_view name : {"a\0b"sv, "can\n"sv, "x\x7f"sv}) {
    CandumpRecord r = record_of(data_frame(0x123, {0x01}), 1000000);
    r.interface = name;
    std::array<char, kCandumpLineMax> out{};
    EXPECT_EQ(format_candump_line(r, out), 0u);
  }
  EXPECT_EQ(parse_ok("(1.0) can-0_x.1 123#").interface, "can-0_x.1");
}

TEST(CandumpParse, ErrorsNameTheColumn) {
  struct Case {
    const char* line;
    int column;
    const char* message_part;
  };
  const Case cases[] = {
      {"", 1, "empty"},
      {"1.0) vcan0 123#", 1, "'('"},
      {"(x.0) vcan0 123#", 2, "seconds"},
      {"(1) vcan0 123#", 3, "'.'"},
      {"(1.) vcan0 123#", 4, "decimals"},
      {"(1.0 vcan0 123#", 5, "')'"},
      {"(1.0)vcan0 123#", 6, "blank"},
      {"(1.0) vcan0", 12, "frame"},
      {"(1.0) vcan0 12#00", 13, "3 hex digits"},
      {"(1.0) vcan0 1234#00", 13, "3 hex digits"},
      {"(1.0) vcan0 800#00", 13, "7FF"},
      {"(1.0) vcan0 40000000#00", 13, "1FFFFFFF"},
      {"(1.0) vcan0 123456789#00", 21, "8 hex"},
      {"(1.0) vcan0 123 00", 16, "'#'"},
      {"(1.0) vcan0 123#0", 17, "odd"},
      {"(1.0) vcan0 123#0G", 18, "hex data"},
      {"(1.0) vcan0 123#G0", 17, "hex data"},
      {"(1.0) vcan0 123#000102030405060708", 33, "8 data bytes"},
      {"(1.0) vcan0 123##G00", 18, "flags digit"},
      {"(1.0) vcan0 123##1000102030405060708", 37, "CAN FD frame: data length"},
      {"(1.0) vcan0 123#R9", 18, "0..8"},
      {"(1.0) vcan0 123#00 X", 20, "after the frame"},
      {"(1.0) vcan0 123#00 R extra", 22, "after the frame"},
      {"(1.0) vcan0 123#R5x", 19, "unexpected character"},
      {"(1.0) averyveryverylongname 123#", 7, "15"},
      {"(1.0) vcan0 20000000#R", 22, "remote"},
  };
  for (const Case& c : cases) {
    const CandumpParseError e = parse_fail(c.line);
    EXPECT_EQ(e.column, c.column) << c.line << ": " << e.message;
    EXPECT_NE(std::string(e.message).find(c.message_part), std::string::npos)
        << c.line << ": " << e.message;
  }
}

TEST(CandumpRoundTrip, EveryFrameKindSurvivesFormatThenParse) {
  std::vector<CanFrame> frames;
  frames.push_back(data_frame(0x000, {}));
  frames.push_back(data_frame(0x7FF, {1, 2, 3, 4, 5, 6, 7, 8}));
  frames.push_back(data_frame(0x1FFFFFFF, {0xFF}, true));
  frames.push_back(data_frame(0x0, {9, 9}, true));
  CanFrame rtr;
  rtr.id = 0x55;
  rtr.remote = true;
  rtr.len = 3;
  frames.push_back(rtr);
  for (const std::uint8_t len : {0, 12, 64}) {  // CAN FD (##F): BRS, and BRS + ESI
    CanFrame fd = data_frame(0x3E3, {});
    fd.fd = true;
    fd.fd_flags = len == 12 ? kFdBrs | kFdEsi : kFdBrs;
    fd.len = len;
    for (std::uint8_t i = 0; i < len; ++i) fd.data[i] = static_cast<std::uint8_t>(i * 37 + 1);
    frames.push_back(fd);
  }
  CanFrame err = data_frame(0x20, {0, 0, 0, 0, 0, 0, 0, 0});  // CAN_ERR_BUSOFF
  err.error = true;
  frames.push_back(err);
  std::uint64_t ts = 1700000000000000;
  for (const CanFrame& f : frames) {
    ts += 1234567;
    const auto in = record_of(f, ts, "vxcan0");
    const std::string line = to_candump_line(in);
    const auto out = parse_ok(line);
    EXPECT_EQ(out.timestamp_us, ts) << line;
    EXPECT_EQ(out.interface, "vxcan0") << line;
    EXPECT_EQ(out.frame.id, f.id) << line;
    EXPECT_EQ(out.frame.extended, f.extended) << line;
    EXPECT_EQ(out.frame.remote, f.remote) << line;
    EXPECT_EQ(out.frame.error, f.error) << line;
    EXPECT_EQ(out.frame.len, f.len) << line;
    EXPECT_EQ(out.frame.fd, f.fd) << line;
    EXPECT_EQ(out.frame.fd_flags, f.fd_flags) << line;
    if (!f.remote) {
      EXPECT_EQ(out.frame.data, f.data) << line;
    }
  }
}

TEST(CandumpReader, SkipsBlankLinesAndNamesSourceLineAndColumn) {
  std::istringstream in(
      "(1.000000) vcan0 001#01\n"
      "\n"
      "   \n"
      "(2.000000) vcan0 002#0203\r\n"
      "(3.000000) vcan0 003#0Z\n"
      "(4.000000) vcan0 004#\n");
  CandumpReader reader(in, "trace.log");
  CandumpRecord r;
  ASSERT_TRUE(reader.next(r));
  EXPECT_EQ(r.frame.id, 1u);
  ASSERT_TRUE(reader.next(r));
  EXPECT_EQ(r.frame.id, 2u);
  EXPECT_EQ(r.frame.len, 2);
  EXPECT_EQ(reader.line_number(), 4);
  EXPECT_FALSE(reader.next(r));
  EXPECT_EQ(reader.error(), "trace.log:5:23: expected a hex data digit");
  // The reader goes on after a bad line, so a tool can report and continue.
  ASSERT_TRUE(reader.next(r));
  EXPECT_EQ(r.frame.id, 4u);
  EXPECT_FALSE(reader.next(r));
  EXPECT_TRUE(reader.error().empty());
}

// Found by fuzzing: seconds * 10^6 wrapped silently for 19-digit seconds. The largest
// timestamp that fits 64 bits of microseconds is 18446744073709.551615 s.
TEST(CandumpReader, TimestampBeyond64BitMicrosecondsIsAnErrorNamingTheColumn) {
  EXPECT_EQ(parse_ok("(18446744073709.551615) vcan0 001#").timestamp_us, UINT64_MAX);
  const CandumpParseError e = parse_fail("(18446744073709.551616) vcan0 001#");
  EXPECT_EQ(e.column, 2);
  EXPECT_EQ(parse_fail("(18446744073710.000000) vcan0 001#").column, 2);
  std::istringstream in("(1.000000) vcan0 001#01\n(9999999999999999999.000000) vcan0 001#\n");
  CandumpReader reader(in, "huge.log");
  CandumpRecord r;
  ASSERT_TRUE(reader.next(r));
  EXPECT_FALSE(reader.next(r));
  EXPECT_EQ(reader.error(), "huge.log:2:2: timestamp beyond 64-bit microseconds");
}

// A transport that hands out queued frames and keeps what was sent, to drive the
// recorder without a bus.
class ScriptedTransport final : public FrameTransport {
 public:
  std::vector<CanFrame> to_receive;
  std::vector<CanFrame> sent;
  SendResult next_send = SendResult::Sent;
  SendResult send(const CanFrame& f) override {
    if (next_send == SendResult::Sent) sent.push_back(f);
    return next_send;
  }
  bool receive(CanFrame& out) override {
    if (to_receive.empty()) return false;
    out = to_receive.front();
    to_receive.erase(to_receive.begin());
    return true;
  }
};

// CLOCK_REALTIME [us], read here rather than through the code under test.
std::uint64_t wall_clock_us() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000u + static_cast<std::uint64_t>(ts.tv_nsec) / 1000u;
}

TEST(RecordingTransport, LogsAcceptedSendsAndReceivesOnly) {
  std::FILE* tmp = std::tmpfile();
  ASSERT_NE(tmp, nullptr);
  ScriptedTransport inner;
  CandumpRecorder recorder(tmp, "vcan0");
  RecordingTransport rec(inner, recorder);

  // The recorder stamps a sent frame with the wall clock: the test's own reading of it
  // before and after bounds the stamp (a year-independent check).
  const std::uint64_t before_us = wall_clock_us();
  EXPECT_EQ(rec.send(data_frame(0x101, {0x11})), SendResult::Sent);
  const std::uint64_t after_us = wall_clock_us();
  inner.next_send = SendResult::WouldBlock;
  EXPECT_EQ(rec.send(data_frame(0x102, {0x22})), SendResult::WouldBlock);  // not logged
  CanFrame in = data_frame(0x201, {0x33, 0x44});
  in.timestamp_us = 1700000000000001;
  inner.to_receive.push_back(in);
  CanFrame got;
  ASSERT_TRUE(rec.receive(got));
  EXPECT_FALSE(rec.receive(got));
  recorder.flush();
  EXPECT_EQ(recorder.lines_written(), 2u);

  std::rewind(tmp);
  std::string text;
  char buf[256];
  while (std::fgets(buf, sizeof buf, tmp)) text += buf;
  std::fclose(tmp);

  std::istringstream lines(text);
  CandumpReader reader(lines, "recording");
  CandumpRecord r;
  ASSERT_TRUE(reader.next(r)) << reader.error();
  EXPECT_EQ(r.frame.id, 0x101u);
  EXPECT_EQ(r.direction, FrameDirection::Sent);
  EXPECT_GE(r.timestamp_us, before_us);
  EXPECT_LE(r.timestamp_us, after_us);
  ASSERT_TRUE(reader.next(r)) << reader.error();
  EXPECT_EQ(r.frame.id, 0x201u);
  EXPECT_EQ(r.direction, FrameDirection::Received);
  EXPECT_EQ(r.timestamp_us, 1700000000000001u);  // the receive timestamp, kept
  EXPECT_FALSE(reader.next(r));
  EXPECT_TRUE(reader.error().empty()) << reader.error();
}

}  // namespace
}  // namespace rig::link
