#include "control_host/remote_port.hpp"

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
  PortRequest req;
  req.op = PortOp::Hello;
  PortReply reply;
  if (!port.call(req, reply) || reply.version != kPortWireVersion ||
      reply.request_size != sizeof(PortRequest) || reply.reply_size != sizeof(PortReply)) {
    if (error)
      *error = "robot '" + name + "' speaks another port protocol (version " + std::to_string(reply.version) +
               ", want " + std::to_string(kPortWireVersion) + ")";
    return std::nullopt;
  }
  port.body_ = reply.body;
  port.lockstep_ = (reply.flags & kReplyLockstep) != 0;
  port.shared_clock_ = (reply.flags & kReplySharedClock) != 0;
  return port;
}

RemoteHardwarePort::RemoteHardwarePort(RemoteHardwarePort&& other) noexcept
    : fd_(other.fd_), wake_fd_(other.wake_fd_), wake_period_ms_(other.wake_period_ms_),
      wait_service_(std::move(other.wait_service_)), broken_(other.broken_), lockstep_(other.lockstep_), shared_clock_(other.shared_clock_), body_(other.body_),
      last_encoders_(other.last_encoders_), frame_buffer_(other.frame_buffer_),
      stats_(other.stats_), pending_wheels_(other.pending_wheels_),
      pending_probes_(other.pending_probes_), pending_probes_count_(other.pending_probes_count_),
      have_step_(other.have_step_), step_t_us_(other.step_t_us_),
      step_has_frame_(other.step_has_frame_), step_frame_(other.step_frame_) {
  other.fd_ = -1;
}

RemoteHardwarePort::~RemoteHardwarePort() {
  if (fd_ >= 0) ::close(fd_);
}

bool RemoteHardwarePort::call(const PortRequest& req, PortReply& reply,
                              std::span<std::uint8_t> pixels, std::size_t* pixel_bytes, bool serve_while_waiting) {
  if (broken_ || fd_ < 0) return false;
  const auto t0 = std::chrono::steady_clock::now();
  ++stats_.requests;
  if (::send(fd_, &req, sizeof req, MSG_NOSIGNAL) != static_cast<ssize_t>(sizeof req)) {
    broken_ = true;
    return false;
  }
  if (serve_while_waiting) await_reply();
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
  if (pixel_bytes) *pixel_bytes = static_cast<std::size_t>(n) - sizeof reply;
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

bool RemoteHardwarePort::read_camera_frame(std::span<std::uint8_t> buffer, FrameInfo& info) {
  if (have_step_ && !frame_buffer_.empty()) {
    // The Step brought the frame into frame_buffer_.
    if (broken_ || !step_has_frame_) return false;
    const std::size_t bytes =
        static_cast<std::size_t>(step_frame_.width_px) * static_cast<std::size_t>(step_frame_.height_px);
    if (buffer.size() < bytes) return false;
    if (buffer.data() != frame_buffer_.data()) std::memcpy(buffer.data(), frame_buffer_.data(), bytes);
    info = step_frame_;
    return true;
  }
  PortRequest req;
  req.op = PortOp::ReadFrame;
  req.max_frame_bytes = static_cast<std::uint32_t>(buffer.size());
  PortReply reply;
  if (!call(req, reply, buffer) || !reply.ok) return false;
  info = reply.frame;
  return true;
}

EncoderCounts RemoteHardwarePort::read_encoders() {
  if (have_step_) return last_encoders_;  // latched by the Step
  PortRequest req;
  req.op = PortOp::ReadEncoders;
  PortReply reply;
  if (call(req, reply)) last_encoders_ = reply.encoders;
  return last_encoders_;
}

void RemoteHardwarePort::set_wheel_command(const WheelCommand& command) {
  if (lockstep_) {
    pending_wheels_ = command;  // goes with the next Step, before its wait
    return;
  }
  PortRequest req;
  req.op = PortOp::SetWheels;
  req.wheels = command;
  PortReply reply;
  call(req, reply);
}

std::uint64_t RemoteHardwarePort::now_us() {
  if (have_step_) return step_t_us_;  // a lockstep clock stands still between Steps
  PortRequest req;
  req.op = PortOp::Now;
  PortReply reply;
  return call(req, reply) ? reply.t_us : 0;
}

void RemoteHardwarePort::wait_until_us(std::uint64_t t_us) {
  PortRequest req;
  PortReply reply;
  if (!lockstep_) {
    req.op = PortOp::WaitUntil;
    req.t_us = t_us;
    call(req, reply, {}, nullptr, /*serve_while_waiting=*/true);
    return;
  }
  req.op = PortOp::Step;
  req.t_us = t_us;
  req.wheels = pending_wheels_;
  req.probe_count = static_cast<std::uint32_t>(pending_probes_count_);
  for (std::size_t i = 0; i < pending_probes_count_; ++i) req.probes[i] = pending_probes_[i];
  pending_probes_count_ = 0;
  req.max_frame_bytes = static_cast<std::uint32_t>(frame_buffer_.size());
  std::size_t pixel_bytes = 0;
  ++stats_.steps;
  if (!call(req, reply, frame_buffer_, &pixel_bytes, /*serve_while_waiting=*/true) || !reply.ok) {
    broken_ = broken_ || !reply.ok;  // a robot that refuses Step is not one to drive
    step_has_frame_ = false;
    return;
  }
  have_step_ = true;
  step_t_us_ = reply.t_us;
  last_encoders_ = reply.encoders;
  step_frame_ = reply.frame;
  step_has_frame_ = (reply.flags & kReplyFrame) != 0 &&
                    pixel_bytes == static_cast<std::size_t>(reply.frame.width_px) *
                                       static_cast<std::size_t>(reply.frame.height_px);
}

void RemoteHardwarePort::flush() {
  if (!lockstep_) return;
  for (std::size_t i = 0; i < pending_probes_count_; ++i) send_probe(pending_probes_[i]);
  pending_probes_count_ = 0;
  PortRequest req;
  req.op = PortOp::SetWheels;
  req.wheels = pending_wheels_;
  PortReply reply;
  call(req, reply);
}

void RemoteHardwarePort::send_probe(const PortProbe& p) {
  PortRequest req;
  req.op = PortOp::Probe;
  req.probe_event = p.event;
  req.action_id = p.action_id;
  req.action = p.action;
  req.probe_ok = p.ok;
  PortReply reply;
  call(req, reply);
}

void RemoteHardwarePort::probe(ProbeEvent event, std::uint16_t action_id, route::Action action,
                               bool ok) {
  const PortProbe p{.event = static_cast<std::uint8_t>(event),
                    .action = static_cast<std::uint8_t>(action),
                    .ok = static_cast<std::uint8_t>(ok ? 1 : 0),
                    .reserved = 0,
                    .action_id = action_id};
  if (!lockstep_) return send_probe(p);
  if (pending_probes_count_ == pending_probes_.size()) {
    // More than a Step carries: the oldest go now, in order (the clock has not moved since
    // they were made, so they land at the same moment).
    for (std::size_t i = 0; i < pending_probes_count_; ++i) send_probe(pending_probes_[i]);
    pending_probes_count_ = 0;
  }
  pending_probes_[pending_probes_count_++] = p;
}

}  // namespace rig::control
