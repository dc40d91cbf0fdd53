// A candump -L log written by the rig's recorder is read back by python-can's
// CanutilsLogReader (Debian python3-can, run with /usr/bin/python3 explicitly, since the
// python3 on PATH may be another interpreter without it). Needs no CAN: label unit.
#include <gtest/gtest.h>

#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "link/candump_log.hpp"

namespace rig::link {
namespace {

CanFrame frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  CanFrame f;
  f.id = id;
  for (std::uint8_t b : bytes) f.data[f.len++] = b;
  return f;
}

std::string run(const std::string& command, int& status) {
  std::string out;
  std::FILE* p = ::popen(command.c_str(), "r");
  if (p == nullptr) {
    status = -1;
    return out;
  }
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  status = ::pclose(p);
  return out;
}

TEST(PythonCanInterop, RecorderLogReadsBackInPythonCan) {
  char path[] = "/tmp/rig-python-can-XXXXXX";
  const int fd = ::mkstemp(path);
  ASSERT_GE(fd, 0);
  std::FILE* log = ::fdopen(fd, "w");
  ASSERT_NE(log, nullptr);

  CandumpRecorder recorder(log, "vcan0");  // writes the R/T direction suffix
  std::uint64_t ts = 1700000000123456;     // [us]
  auto stamped = [&](CanFrame f) {
    f.timestamp_us = ts;
    ts += 1001;
    return f;
  };
  recorder.record(stamped(frame(0x123, {0xDE, 0xAD, 0xBE, 0xEF})), FrameDirection::Received);
  recorder.record(stamped(frame(0x000, {})), FrameDirection::Sent);
  recorder.record(stamped(frame(0x7FF, {1, 2, 3, 4, 5, 6, 7, 8})), FrameDirection::Sent);
  CanFrame ext = frame(0x1ABCDEF0, {0x55});
  ext.extended = true;
  recorder.record(stamped(ext), FrameDirection::Received);
  CanFrame rtr = frame(0x321, {});
  rtr.remote = true;
  rtr.len = 4;
  recorder.record(stamped(rtr), FrameDirection::Received);
  // python-can marks a line as an error frame only when CAN_ERR_BUSERROR (0x80) is set.
  CanFrame err = frame(0x80, {0, 0, 0, 0, 0, 0, 0, 0});
  err.error = true;
  recorder.record(stamped(err), FrameDirection::Received);
  std::fclose(log);
  EXPECT_EQ(recorder.lines_written(), 6u);

  int status = 0;
  const std::string out =
      run("/usr/bin/python3 " RIG_TESTS_DIR "/python_can_read.py " + std::string(path), status);
  std::remove(path);
  ASSERT_EQ(status, 0) << "python-can reader failed:\n" << out;

  const std::vector<std::string> expected = {
      "1700000000123456 123 0 0 0 4 DEADBEEF 1",
      "1700000000124457 0 0 0 0 0 - 0",
      "1700000000125458 7FF 0 0 0 8 0102030405060708 0",
      "1700000000126459 1ABCDEF0 1 0 0 1 55 1",
      "1700000000127460 321 0 1 0 4 - 1",
      // python-can 4.1 keeps only "error frame" and the time: its Message defaults to an
      // extended id and drops the error class and data.
      "1700000000128461 0 1 0 1 0 - 1",
  };
  std::istringstream lines(out);
  std::string line;
  std::size_t n = 0;
  while (std::getline(lines, line)) {
    ASSERT_LT(n, expected.size()) << "extra line from python-can: " << line;
    EXPECT_EQ(line, expected[n]) << "message " << n;
    ++n;
  }
  EXPECT_EQ(n, expected.size()) << out;
}

}  // namespace
}  // namespace rig::link
