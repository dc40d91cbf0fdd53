#include "control_host/remote_port.hpp"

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
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  int last_errno = 0;
  for (;;) {
    const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
    if (fd < 0) {
      if (error) *error = std::string("socket: ") + std::strerror(errno);
      return std::nullopt;
    }
    if (::connect(fd, reinterpret_cast<sockaddr*>(&sa), len) == 0) {
      RemoteHardwarePort port(fd);
      PortRequest req;
      req.op = PortOp::Hello;
      PortReply reply;
      if (!port.call(req, reply) || reply.version != kPortWireVersion ||
          reply.request_size != sizeof(PortRequest) || reply.reply_size != sizeof(PortReply)) {
        if (error)
          *error = "robot '" + name + "' speaks another port protocol (version " +
                   std::to_string(reply.version) + ", want " + std::to_string(kPortWireVersion) + ")";
        return std::nullopt;
      }
      port.body_ = reply.body;
      return port;
    }
    last_errno = errno;
    ::close(fd);
    if (std::chrono::steady_clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (error)
    *error = "no robot '" + name + "' to connect to (" + std::strerror(last_errno) +
             "): is firmware_sim's robot running?";
  return std::nullopt;
}

RemoteHardwarePort::RemoteHardwarePort(RemoteHardwarePort&& other) noexcept
    : fd_(other.fd_), broken_(other.broken_), body_(other.body_),
      last_encoders_(other.last_encoders_), stats_(other.stats_) {
  other.fd_ = -1;
}

RemoteHardwarePort::~RemoteHardwarePort() {
  if (fd_ >= 0) ::close(fd_);
}

bool RemoteHardwarePort::call(const PortRequest& req, PortReply& reply,
                              std::span<std::uint8_t> pixels) {
  if (broken_ || fd_ < 0) return false;
  const auto t0 = std::chrono::steady_clock::now();
  ++stats_.requests;
  if (::send(fd_, &req, sizeof req, MSG_NOSIGNAL) != static_cast<ssize_t>(sizeof req)) {
    broken_ = true;
    return false;
  }
  iovec iov[2] = {{&reply, sizeof reply}, {pixels.data(), pixels.size()}};
  msghdr msg{};
  msg.msg_iov = iov;
  msg.msg_iovlen = pixels.empty() ? 1 : 2;
  ssize_t n;
  do {
    n = ::recvmsg(fd_, &msg, 0);
  } while (n < 0 && errno == EINTR);
  const auto us = static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count());
  stats_.round_trip_us += us;
  stats_.max_round_trip_us = std::max(stats_.max_round_trip_us, us);
  if (n < static_cast<ssize_t>(sizeof reply) || (msg.msg_flags & MSG_TRUNC) || reply.op != req.op) {
    broken_ = true;
    return false;
  }
  return true;
}

bool RemoteHardwarePort::read_camera_frame(std::span<std::uint8_t> buffer, FrameInfo& info) {
  PortRequest req;
  req.op = PortOp::ReadFrame;
  req.max_frame_bytes = static_cast<std::uint32_t>(buffer.size());
  PortReply reply;
  if (!call(req, reply, buffer) || !reply.ok) return false;
  info = reply.frame;
  return true;
}

EncoderCounts RemoteHardwarePort::read_encoders() {
  PortRequest req;
  req.op = PortOp::ReadEncoders;
  PortReply reply;
  if (call(req, reply)) last_encoders_ = reply.encoders;
  return last_encoders_;
}

void RemoteHardwarePort::set_wheel_command(const WheelCommand& command) {
  PortRequest req;
  req.op = PortOp::SetWheels;
  req.wheels = command;
  PortReply reply;
  call(req, reply);
}

std::uint64_t RemoteHardwarePort::now_us() {
  PortRequest req;
  req.op = PortOp::Now;
  PortReply reply;
  return call(req, reply) ? reply.t_us : 0;
}

void RemoteHardwarePort::wait_until_us(std::uint64_t t_us) {
  PortRequest req;
  req.op = PortOp::WaitUntil;
  req.t_us = t_us;
  PortReply reply;
  call(req, reply);
}

void RemoteHardwarePort::probe(ProbeEvent event, std::uint16_t action_id, route::Action action,
                               bool ok) {
  PortRequest req;
  req.op = PortOp::Probe;
  req.probe_event = static_cast<std::uint8_t>(event);
  req.action_id = action_id;
  req.action = static_cast<std::uint8_t>(action);
  req.probe_ok = ok ? 1 : 0;
  PortReply reply;
  call(req, reply);
}

}  // namespace rig::control
