#include "firmware_sim/port_server.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstddef>
#include <cstring>

namespace rig::sim {

namespace {

std::uint64_t wall_now_us() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
      std::chrono::steady_clock::now().time_since_epoch()).count());
}

}  // namespace

std::optional<PortServer> PortServer::open(const std::string& name, control::HardwarePort& port,
                                           bool lockstep, std::string* error) {
  sockaddr_un sa{};
  const socklen_t len = control::port_socket_address(name, sa);
  if (len == 0) {
    if (error) *error = "robot name '" + name + "' is too long";
    return std::nullopt;
  }
  const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    if (error) *error = std::string("socket: ") + std::strerror(errno);
    return std::nullopt;
  }
  if (::bind(fd, reinterpret_cast<sockaddr*>(&sa), len) != 0 || ::listen(fd, 2) != 0) {
    if (error)
      *error = "cannot serve robot '" + name + "': " + std::strerror(errno) +
               (errno == EADDRINUSE ? " (another robot of that name runs)" : "");
    ::close(fd);
    return std::nullopt;
  }
  return PortServer(fd, port, lockstep);
}

PortServer::PortServer(PortServer&& other) noexcept
    : listen_fd_(other.listen_fd_), port_(other.port_), lockstep_(other.lockstep_),
      shared_clock_(other.shared_clock_), pixels_(std::move(other.pixels_)),
      stats_(other.stats_), client_hook_(std::move(other.client_hook_)) {
  other.listen_fd_ = -1;
}

PortServer::~PortServer() {
  if (listen_fd_ >= 0) ::close(listen_fd_);
}

std::size_t PortServer::read_frame(std::uint32_t max_bytes, control::FrameInfo& info) {
  if (pixels_.size() < max_bytes) pixels_.resize(max_bytes);
  if (!port_->read_camera_frame({pixels_.data(), max_bytes}, info)) return 0;
  return static_cast<std::size_t>(info.width_px) * static_cast<std::size_t>(info.height_px);
}

bool PortServer::answer(int client) {
  control::PortRequest req;
  const ssize_t n = ::recv(client, &req, sizeof req, 0);
  if (n <= 0) return false;
  ++stats_.requests;
  // A version 1 request is the version 2 one cut short before probe_count: the fields it
  // lacks keep their defaults (no probes), and Step is refused to it.
  const bool v2 = n == static_cast<ssize_t>(sizeof req) && req.version == control::kPortWireVersion;
  const bool v1 = n == static_cast<ssize_t>(control::kPortRequestBytesV1) &&
                  req.version == control::kPortWireVersionV1;
  if (v1) {
    req.probe_count = 0;
  }
  control::PortReply reply;
  reply.reply_size = sizeof(control::PortReply);
  reply.op = req.op;
  reply.version = v1 ? control::kPortWireVersionV1 : control::kPortWireVersion;
  reply.request_size = static_cast<std::uint32_t>(v1 ? control::kPortRequestBytesV1 : sizeof req);
  std::size_t pixel_bytes = 0;
  auto probe = [&](std::uint8_t event, std::uint16_t id, std::uint8_t action, bool ok) {
    if (event > 1 || action >= route::kActionCount) return false;
    port_->probe(static_cast<control::ProbeEvent>(event), id, static_cast<route::Action>(action), ok);
    return true;
  };
  if (!v1 && !v2) {
    ++stats_.bad_requests;
    reply.ok = 0;
  } else {
    reply.ok = 1;
    switch (req.op) {
      case control::PortOp::Hello:
        reply.body = port_->describe();
        if (lockstep_) reply.flags |= control::kReplyLockstep;
        if (lockstep_ && shared_clock_) reply.flags |= control::kReplySharedClock;
        break;
      case control::PortOp::ReadFrame:
        pixel_bytes = read_frame(req.max_frame_bytes, reply.frame);
        reply.ok = pixel_bytes > 0 ? 1 : 0;
        break;
      case control::PortOp::ReadEncoders: reply.encoders = port_->read_encoders(); break;
      case control::PortOp::SetWheels: port_->set_wheel_command(req.wheels); break;
      case control::PortOp::Now: reply.t_us = port_->now_us(); break;
      case control::PortOp::WaitUntil:
        ++stats_.waits;
        port_->wait_until_us(req.t_us);
        reply.t_us = port_->now_us();
        break;
      case control::PortOp::Probe:
        if (!probe(req.probe_event, req.action_id, req.action, req.probe_ok != 0)) {
          ++stats_.bad_requests;
          reply.ok = 0;
        }
        break;
      case control::PortOp::Step:
        // The sequence of single ops it stands for (port_wire.hpp), in that order.
        if (!v2 || req.probe_count > control::kMaxStepProbes) {
          ++stats_.bad_requests;
          reply.ok = 0;
          break;
        }
        ++stats_.steps;
        for (std::uint32_t i = 0; i < req.probe_count; ++i) {
          const control::PortProbe& p = req.probes[i];
          if (!probe(p.event, p.action_id, p.action, p.ok != 0)) ++stats_.bad_requests;
        }
        port_->set_wheel_command(req.wheels);
        port_->wait_until_us(req.t_us);
        reply.t_us = port_->now_us();
        reply.encoders = port_->read_encoders();
        pixel_bytes = read_frame(req.max_frame_bytes, reply.frame);
        if (pixel_bytes > 0) reply.flags |= control::kReplyFrame;
        break;
      default:
        ++stats_.bad_requests;
        reply.ok = 0;
    }
  }
  iovec iov[2] = {{&reply, sizeof reply}, {pixels_.data(), pixel_bytes}};
  msghdr msg{};
  msg.msg_iov = iov;
  msg.msg_iovlen = pixel_bytes ? 2 : 1;
  return ::sendmsg(client, &msg, MSG_NOSIGNAL) >= 0;
}

void PortServer::serve(const std::function<bool()>& should_stop, std::uint64_t idle_step_us) {
  int client = -1;
  while (!should_stop()) {
    if (client < 0) {
      pollfd p{listen_fd_, POLLIN, 0};
      // Waiting a wall-clock step keeps a lockstep clock from racing while nobody drives.
      if (::poll(&p, 1, static_cast<int>(idle_step_us / 1000)) > 0 && (p.revents & POLLIN)) {
        client = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
        if (client >= 0) ++stats_.connections;
        if (client >= 0 && client_hook_) client_hook_(true);
        continue;
      }
      // Nobody drives: keep the world's clock (and its control socket) going, wheels still.
      port_->set_wheel_command({});
      port_->wait_until_us(port_->now_us() + idle_step_us);
      continue;
    }
    pollfd p{client, POLLIN, 0};
    const std::uint64_t wait_start_us = wall_now_us();
    const int r = ::poll(&p, 1, 100);
    const std::uint64_t answer_start_us = wall_now_us();
    stats_.wait_us += answer_start_us - wait_start_us;
    if (r < 0 && errno != EINTR) break;
    if (r <= 0) continue;
    const bool alive = answer(client);
    stats_.answer_us += wall_now_us() - answer_start_us;
    if (!alive) {
      ::close(client);
      client = -1;
      port_->set_wheel_command({});  // the watchdog: no controller, no motion
      if (client_hook_) client_hook_(false);
    }
  }
  if (client >= 0) {
    ::close(client);
    if (client_hook_) client_hook_(false);  // (a fleet's clock must not wait for it)
  }
  port_->set_wheel_command({});
}

}  // namespace rig::sim
