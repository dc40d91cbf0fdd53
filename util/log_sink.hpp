// LogSink: where a component's event log lines go — stderr on Linux (FileLogSink), the
// console UART on the firmware. A line is one TextLine's text without its newline.
//
// Contract: line() may be called from inside the control host's tick: an implementation
// must not allocate and must return promptly (it may block on a UART's FIFO, a few ms at
// most for a line of TextLine::kCapacity bytes).
#pragma once

#include <string_view>

namespace rig::util {

class LogSink {
 public:
  virtual ~LogSink() = default;
  virtual void line(std::string_view text) = 0;
};

}  // namespace rig::util
