// FileLogSink: a LogSink (log_sink.hpp) onto a stdio stream, one line per call. Linux only
// (the firmware has no stdio: its sink is the console UART).
#pragma once

#include <cstdio>
#include <string_view>

#include "util/log_sink.hpp"

namespace rig::util {

class FileLogSink final : public LogSink {
 public:
  explicit FileLogSink(std::FILE* to) : to_(to) {}
  void line(std::string_view text) override {
    std::fwrite(text.data(), 1, text.size(), to_);
    std::fputc('\n', to_);
  }

 private:
  std::FILE* to_;
};

}  // namespace rig::util
