#include "link/serial_stream.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace rig::link {

namespace {
std::string errno_text(const char* call) { return std::string(call) + ": " + std::strerror(errno); }
}  // namespace

SerialStream::SerialStream(int fd) : fd_(fd) {
  termios t{};
  if (::tcgetattr(fd_, &t) == 0) {
    ::cfmakeraw(&t);
    if (::tcsetattr(fd_, TCSANOW, &t) != 0) error_ = errno_text("tcsetattr");
  }  // not a tty (a pipe or socket in a test): raw already
  const int flags = ::fcntl(fd_, F_GETFL);
  if (flags < 0 || ::fcntl(fd_, F_SETFL, flags | O_NONBLOCK) != 0) error_ = errno_text("fcntl");
}

SerialStream::~SerialStream() {
  if (fd_ >= 0) ::close(fd_);
}

std::size_t SerialStream::read(std::span<char> out) {
  const ssize_t n = ::read(fd_, out.data(), out.size());
  if (n > 0) return static_cast<std::size_t>(n);
  // EAGAIN: nothing waiting; EIO: a pty whose slave side is not open (yet, or any more).
  if (n < 0 && errno != EAGAIN && errno != EINTR && errno != EIO) error_ = errno_text("read");
  return 0;
}

void SerialStream::write(std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd_, bytes.data(), bytes.size());
    if (n > 0) {
      bytes.remove_prefix(static_cast<std::size_t>(n));
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EINTR) {
      error_ = errno_text("write");
      return;
    }
    pollfd p{fd_, POLLOUT, 0};
    ::poll(&p, 1, 100);
  }
}

PtyPair open_pty() {
  PtyPair p;
  const int fd = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) {
    p.error = errno_text("posix_openpt");
    return p;
  }
  char name[128];
  if (::grantpt(fd) != 0 || ::unlockpt(fd) != 0 || ::ptsname_r(fd, name, sizeof name) != 0) {
    p.error = errno_text("grantpt/unlockpt/ptsname_r");
    ::close(fd);
    return p;
  }
  p.master_fd = fd;
  p.slave_path = name;
  return p;
}

}  // namespace rig::link
