#include "firmware_sim/world_control.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <vector>

namespace rig::sim {
namespace {

socklen_t abstract_address(const std::string& name, sockaddr_un& addr) {
  std::memset(&addr, 0, sizeof addr);
  addr.sun_family = AF_UNIX;
  const std::size_t n = std::min(name.size(), sizeof(addr.sun_path) - 1);
  std::memcpy(addr.sun_path + 1, name.data(), n);  // sun_path[0] = '\0': abstract
  return static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + 1 + n);
}

}  // namespace

std::optional<WorldControlServer> WorldControlServer::open(const std::string& name,
                                                           std::string* error) {
  if (name.empty() || name.size() > sizeof(sockaddr_un::sun_path) - 2) {
    if (error) *error = "world socket name must be 1..106 characters";
    return std::nullopt;
  }
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    if (error) *error = std::string("socket: ") + std::strerror(errno);
    return std::nullopt;
  }
  sockaddr_un addr;
  const socklen_t len = abstract_address(name, addr);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), len) != 0) {
    if (error) *error = "bind world socket @" + name + ": " + std::strerror(errno);
    ::close(fd);
    return std::nullopt;
  }
  return WorldControlServer(fd, name);
}

WorldControlServer::WorldControlServer(WorldControlServer&& other) noexcept
    : fd_(other.fd_), name_(std::move(other.name_)), intercept_(std::move(other.intercept_)) {
  other.fd_ = -1;
}

WorldControlServer& WorldControlServer::operator=(WorldControlServer&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    name_ = std::move(other.name_);
    intercept_ = std::move(other.intercept_);
    other.fd_ = -1;
  }
  return *this;
}

WorldControlServer::~WorldControlServer() {
  if (fd_ >= 0) ::close(fd_);
}

int WorldControlServer::poll(World& world) {
  int served = 0;
  char buf[kMaxRequestBytes + 1];
  for (;;) {
    sockaddr_un peer;
    socklen_t peer_len = sizeof peer;
    const ssize_t n = ::recvfrom(fd_, buf, sizeof buf, MSG_TRUNC,
                                 reinterpret_cast<sockaddr*>(&peer), &peer_len);
    if (n < 0) break;  // EAGAIN: nothing pending (or a transient error: try next poll)
    std::string reply;
    if (static_cast<std::size_t>(n) > kMaxRequestBytes) {
      reply = "error: request longer than " + std::to_string(kMaxRequestBytes) + " bytes";
    } else {
      const std::string_view request(buf, static_cast<std::size_t>(n));
      if (request.find('\n') != std::string_view::npos &&
          request.find('\n') + 1 < request.size()) {
        reply = "error: one command per request";
      } else {
        const std::string_view command = request.substr(0, request.find('\n'));
        std::optional<CommandResult> own = intercept_ ? intercept_(command) : std::nullopt;
        const CommandResult r = own ? *own : world.apply(command);
        reply = r.ok ? (r.message.empty() ? "ok" : "ok\n" + r.message) : "error: " + r.message;
      }
    }
    if (reply.size() > kMaxReplyBytes) reply.resize(kMaxReplyBytes);
    if (peer_len > sizeof(sa_family_t))  // an unbound client cannot be answered
      ::sendto(fd_, reply.data(), reply.size(), MSG_DONTWAIT,
               reinterpret_cast<sockaddr*>(&peer), peer_len);
    ++served;
  }
  return served;
}

int WorldControlServer::wait_and_poll(World& world, int timeout_ms) {
  pollfd p{fd_, POLLIN, 0};
  ::poll(&p, 1, timeout_ms);
  return poll(world);
}

std::optional<std::string> world_request(const std::string& name, const std::string& command,
                                         int timeout_ms, std::string* error) {
  if (command.size() > kMaxRequestBytes) {
    if (error) *error = "command longer than " + std::to_string(kMaxRequestBytes) + " bytes";
    return std::nullopt;
  }
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    if (error) *error = std::string("socket: ") + std::strerror(errno);
    return std::nullopt;
  }
  // Autobind: the kernel gives the client an abstract address the reply can come back to.
  sa_family_t family = AF_UNIX;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&family), sizeof family) != 0) {
    if (error) *error = std::string("bind client socket: ") + std::strerror(errno);
    ::close(fd);
    return std::nullopt;
  }
  sockaddr_un addr;
  const socklen_t len = abstract_address(name, addr);
  if (::sendto(fd, command.data(), command.size(), 0, reinterpret_cast<sockaddr*>(&addr), len) < 0) {
    if (error)
      *error = "no world '@" + name + "' (" + std::strerror(errno) + "); is the simulator running?";
    ::close(fd);
    return std::nullopt;
  }
  pollfd p{fd, POLLIN, 0};
  const int ready = ::poll(&p, 1, timeout_ms);
  if (ready <= 0) {
    if (error) *error = "no reply from world '@" + name + "' within " + std::to_string(timeout_ms) + " ms";
    ::close(fd);
    return std::nullopt;
  }
  std::vector<char> buf(kMaxReplyBytes);
  const ssize_t n = ::recv(fd, buf.data(), buf.size(), 0);
  ::close(fd);
  if (n < 0) {
    if (error) *error = std::string("recv: ") + std::strerror(errno);
    return std::nullopt;
  }
  return std::string(buf.data(), static_cast<std::size_t>(n));
}

}  // namespace rig::sim
