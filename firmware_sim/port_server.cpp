#include "firmware_sim/port_server.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstddef>
#include <cstring>

#include "hal/local_socket.hpp"

namespace rig::sim {

namespace {

int listen_on(const sockaddr_un& sa, socklen_t len, int type, const std::string& name, std::string* error) {
  const int fd = ::socket(AF_UNIX, type | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    if (error) *error = std::string("socket: ") + std::strerror(errno);
    return -1;
  }
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&sa), len) != 0 || ::listen(fd, 2) != 0) {
    if (error)
      *error = "cannot serve robot '" + name + "': " + std::strerror(errno) +
               (errno == EADDRINUSE ? " (another robot of that name runs)" : "");
    ::close(fd);
    return -1;
  }
  return fd;
}

// Reads exactly out.size() bytes from a stream socket (blocking); false at EOF or error.
bool read_all(int fd, void* out, std::size_t n) {
  auto* p = static_cast<std::uint8_t*>(out);
  while (n > 0) {
    const ssize_t got = ::recv(fd, p, n, 0);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) return false;
    p += got;
    n -= static_cast<std::size_t>(got);
  }
  return true;
}

bool send_all(int fd, iovec* iov, int count) {
  while (count > 0) {
    msghdr msg{};
    msg.msg_iov = iov;
    msg.msg_iovlen = static_cast<std::size_t>(count);
    ssize_t sent = ::sendmsg(fd, &msg, MSG_NOSIGNAL);
    if (sent < 0 && errno == EINTR) continue;
    if (sent < 0) return false;
    while (count > 0 && static_cast<std::size_t>(sent) >= iov->iov_len) {
      sent -= static_cast<ssize_t>(iov->iov_len);
      ++iov;
      --count;
    }
    if (count > 0) {
      iov->iov_base = static_cast<std::uint8_t*>(iov->iov_base) + sent;
      iov->iov_len -= static_cast<std::size_t>(sent);
    }
  }
  return true;
}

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
  sockaddr_un serial_sa{};
  const socklen_t serial_len = control::port_serial_socket_address(name, serial_sa);
  if (serial_len == 0) {
    if (error) *error = "robot name '" + name + "' is too long";
    return std::nullopt;
  }
  const int fd = listen_on(sa, len, SOCK_SEQPACKET, name, error);
  if (fd < 0) return std::nullopt;
  const int serial_fd = listen_on(serial_sa, serial_len, SOCK_STREAM, name, error);
  if (serial_fd < 0) {
    ::close(fd);
    return std::nullopt;
  }
  return PortServer(fd, serial_fd, port, lockstep);
}

PortServer::PortServer(PortServer&& other) noexcept
    : listen_fd_(other.listen_fd_), serial_listen_fd_(other.serial_listen_fd_), port_(other.port_),
      lockstep_(other.lockstep_),
      shared_clock_(other.shared_clock_), pixels_(std::move(other.pixels_)),
      stats_(other.stats_), client_hook_(std::move(other.client_hook_)) {
  other.listen_fd_ = -1;
  other.serial_listen_fd_ = -1;
  nv_ = other.nv_;
}

PortServer::~PortServer() {
  if (listen_fd_ >= 0) ::close(listen_fd_);
  if (serial_listen_fd_ >= 0) ::close(serial_listen_fd_);
}

// One request in, as a datagram or a stream frame: the request struct and what follows
// it. The byte count received (request + payload), or -1 when the client is gone or a
// stream frame is out of step (the connection is then dropped: there is no resyncing).
ssize_t PortServer::receive(int client, bool stream, control::PortRequest& req) {
  iovec iov[2] = {{&req, sizeof req}, {nv_in_.data(), nv_in_.size()}};
  if (!stream) {
    msghdr msg{};
    msg.msg_iov = iov;
    msg.msg_iovlen = 2;
    const ssize_t n = ::recvmsg(client, &msg, 0);
    if (n > 0 && (msg.msg_flags & MSG_TRUNC)) return 0;  // too long: answered as bad
    return n <= 0 ? -1 : n;
  }
  std::uint8_t header[control::kPortFrameHeaderBytes];
  if (!read_all(client, header, sizeof header)) return -1;
  const auto length = control::port_frame_length(header);
  if (!length) {
    ++stats_.bad_requests;
    return -1;
  }
  if (*length > sizeof req + nv_in_.size()) {
    ++stats_.bad_requests;
    return -1;
  }
  const std::size_t head = std::min(*length, sizeof req);
  if (!read_all(client, &req, head) || !read_all(client, nv_in_.data(), *length - head)) return -1;
  return static_cast<ssize_t>(*length);
}

bool PortServer::send(int client, bool stream, const control::PortReply& reply,
                      const std::uint8_t* after, std::size_t after_bytes) {
  std::uint8_t header[control::kPortFrameHeaderBytes];
  control::port_frame_header(sizeof reply + after_bytes, header);
  iovec iov[3] = {{header, sizeof header},
                  {const_cast<control::PortReply*>(&reply), sizeof reply},
                  {const_cast<std::uint8_t*>(after), after_bytes}};
  if (stream) return send_all(client, iov, after_bytes ? 3 : 2);
  msghdr msg{};
  msg.msg_iov = iov + 1;
  msg.msg_iovlen = after_bytes ? 2 : 1;
  return ::sendmsg(client, &msg, MSG_NOSIGNAL) >= 0;
}

std::size_t PortServer::read_frame(std::uint32_t max_bytes, control::FrameInfo& info) {
  if (pixels_.size() < max_bytes) pixels_.resize(max_bytes);
  if (!port_->read_camera_frame({pixels_.data(), max_bytes}, info)) return 0;
  return static_cast<std::size_t>(info.width_px) * static_cast<std::size_t>(info.height_px);
}

bool PortServer::answer(int client, bool stream) {
  control::PortRequest req;
  const ssize_t n = receive(client, stream, req);
  if (n < 0) return false;
  ++stats_.requests;
  // A version 1 request is the version 2 one cut short before probe_count: the fields it
  // lacks keep their defaults (no probes), and Step is refused to it. Only NvWrite carries
  // bytes after the request.
  const bool nv_write = req.op == control::PortOp::NvWrite;
  const std::size_t payload_bytes = nv_write ? req.max_frame_bytes : 0;
  const bool v2 = n == static_cast<ssize_t>(sizeof req + payload_bytes) && req.version == control::kPortWireVersion &&
                  (!nv_write || (payload_bytes >= 1 && req.t_us <= control::kPortNvBytes &&
                                 payload_bytes <= control::kPortNvBytes - req.t_us));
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
      case control::PortOp::NvRead:
        reply.ok = v2 ? 1 : 0;
        if (v2) return send(client, stream, reply, nv_.data(), nv_.size());
        break;
      case control::PortOp::NvWrite:
        reply.ok = v2 ? 1 : 0;
        if (v2) {
          std::copy_n(nv_in_.begin(), req.max_frame_bytes, nv_.begin() + static_cast<std::ptrdiff_t>(req.t_us));
          ++stats_.nv_writes;
        }
        break;
      default:
        ++stats_.bad_requests;
        reply.ok = 0;
    }
  }
  return send(client, stream, reply, pixels_.data(), pixel_bytes);
}

void PortServer::serve(const std::function<bool()>& should_stop, std::uint64_t idle_step_us) {
  int client = -1;
  bool stream = false;  // the client came over the serial socket (framed stream)
  while (!should_stop()) {
    if (client < 0) {
      pollfd p[2] = {{listen_fd_, POLLIN, 0}, {serial_listen_fd_, POLLIN, 0}};
      // Waiting a wall-clock step keeps a lockstep clock from racing while nobody drives.
      if (::poll(p, 2, static_cast<int>(idle_step_us / 1000)) > 0 && ((p[0].revents | p[1].revents) & POLLIN)) {
        stream = (p[0].revents & POLLIN) == 0;
        client = ::accept4(stream ? serial_listen_fd_ : listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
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
    const bool alive = answer(client, stream);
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
