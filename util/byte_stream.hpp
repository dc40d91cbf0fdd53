// ByteStream: a serial line as the portable code sees it — the firmware's UARTs, a pty or
// tty on Linux (link/serial_stream.hpp), a stream socket. Non-blocking read; write of
// whole messages (a UART's write may wait on its FIFO, never on the peer).
#pragma once

#include <cstddef>
#include <span>
#include <string_view>

namespace rig::util {

class ByteStream {
 public:
  virtual ~ByteStream() = default;
  virtual std::size_t read(std::span<char> out) = 0;  // bytes copied; 0: none waiting
  virtual void write(std::string_view bytes) = 0;
  virtual int fd() const { return -1; }  // pollable when readable, or -1
};

}  // namespace rig::util
