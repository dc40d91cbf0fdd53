#include "control_host/remote_port.hpp"

#include "hal/local_socket.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>

namespace rig::control {

std::optional<RemoteHardwarePort> RemoteHardwarePort::connect(const std::string& name,
                                                              int timeout_ms,
                                                              std::string* error) {
  sockaddr_un sa{};
  const socklen_t len = port_socket_address(name, sa);
  if (len == 0) {
    if (error) *error = "robot name '" + name + "' is too long";
    return std::nullopt;
  }
  std::string why;
  const int fd = connect_local_socket(sa, len, timeout_ms, &why);
  if (fd < 0) {
    if (error) *error = "no robot '" + name + "' to connect to (" + why + "): is firmware_sim's robot running?";
    return std::nullopt;
  }
  RemoteHardwarePort port(fd);
  std::uint32_t version = 0;
  if (!port.hello(&version)) {
    if (error)
      *error = "robot '" + name + "' speaks another port protocol (version " + std::to_string(version) +
               ", want " + std::to_string(kPortWireVersion) + ")";
    return std::nullopt;
  }
  return port;
}

RemoteHardwarePort::RemoteHardwarePort(RemoteHardwarePort&& other) noexcept
    : PortClient(other), fd_(other.fd_), wake_fd_(other.wake_fd_), wake_period_ms_(other.wake_period_ms_),
      wait_service_(std::move(other.wait_service_)) {
  other.fd_ = -1;
}

RemoteHardwarePort::~RemoteHardwarePort() {
  if (fd_ >= 0) ::close(fd_);
}

bool RemoteHardwarePort::transfer(const PortRequest& req, std::span<const std::uint8_t> payload,
                                  PortReply& reply, std::span<std::uint8_t> after,
                                  std::size_t* after_bytes, bool serve_while_waiting) {
  if (fd_ < 0) return false;
  const auto t0 = std::chrono::steady_clock::now();
  iovec out[2] = {{const_cast<PortRequest*>(&req), sizeof req},
                  {const_cast<std::uint8_t*>(payload.data()), payload.size()}};
  msghdr sent{};
  sent.msg_iov = out;
  sent.msg_iovlen = payload.empty() ? 1 : 2;
  if (::sendmsg(fd_, &sent, MSG_NOSIGNAL) != static_cast<ssize_t>(sizeof req + payload.size())) return false;
  if (serve_while_waiting) await_reply();
  iovec iov[2] = {{&reply, sizeof reply}, {after.data(), after.size()}};
  msghdr msg{};
  msg.msg_iov = iov;
  msg.msg_iovlen = after.empty() ? 1 : 2;
  ssize_t n;
  do {
    n = ::recvmsg(fd_, &msg, 0);
  } while (n < 0 && errno == EINTR);
  note_round_trip(static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count()));
  if (n < static_cast<ssize_t>(sizeof reply) || (msg.msg_flags & MSG_TRUNC)) return false;
  *after_bytes = static_cast<std::size_t>(n) - sizeof reply;
  return true;
}

void RemoteHardwarePort::set_wait_service(int wake_fd, int period_ms, std::function<void()> service) {
  wake_fd_ = wake_fd;
  wake_period_ms_ = period_ms;
  wait_service_ = std::move(service);
}

void RemoteHardwarePort::await_reply() {
  if (!wait_service_) return;  // recvmsg blocks
  for (;;) {
    pollfd fds[2] = {{fd_, POLLIN, 0}, {wake_fd_, POLLIN, 0}};
    const int n = ::poll(fds, wake_fd_ >= 0 ? 2 : 1, wake_period_ms_);
    if (n < 0 && errno != EINTR) return;      // recvmsg reports what is wrong
    if (n > 0 && fds[0].revents != 0) return;  // the reply (or a hang-up) is there
    wait_service_();
  }
}

}  // namespace rig::control
