// SerialStream: a ByteStream (slcan_transport.hpp) on a Linux tty or pty file descriptor
// in raw mode: the Linux end of a serial line that carries slcan (tests, and tools that
// play the adapter's host or the adapter itself on a pseudo-terminal).
//
// Contract: read() never blocks (O_NONBLOCK); write() writes the whole of its bytes,
// waiting (poll) while the line is full. Errors are kept in error(), never thrown.
#pragma once

#include <string>
#include <string_view>

#include "link/slcan_transport.hpp"

namespace rig::link {

class SerialStream final : public ByteStream {
 public:
  // Takes ownership of `fd` (closed by the destructor) and puts it in raw, non-blocking mode.
  explicit SerialStream(int fd);
  ~SerialStream() override;
  SerialStream(const SerialStream&) = delete;
  SerialStream& operator=(const SerialStream&) = delete;

  std::size_t read(std::span<char> out) override;
  void write(std::string_view bytes) override;
  int fd() const override { return fd_; }
  // "" while the line works; else the failing call and errno's text.
  const std::string& error() const { return error_; }

 private:
  int fd_;
  std::string error_;
};

// A new pseudo-terminal: the master side as a SerialStream and the slave's path (the
// "serial device" a host program opens). Empty path and an error on failure.
struct PtyPair {
  int master_fd = -1;
  std::string slave_path;
  std::string error;
};
PtyPair open_pty();

}  // namespace rig::link
