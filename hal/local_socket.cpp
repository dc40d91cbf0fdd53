#include "hal/local_socket.hpp"
#include "hal/arm_wire.hpp"

#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstddef>
#include <cstring>
#include <thread>

namespace rig::control {

namespace {

socklen_t abstract_address(const std::string& addr, sockaddr_un& sa) {
  sa = sockaddr_un{};
  sa.sun_family = AF_UNIX;
  if (addr.size() > sizeof(sa.sun_path)) return 0;
  std::memcpy(sa.sun_path, addr.data(), addr.size());
  return static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + addr.size());
}

}  // namespace

socklen_t port_socket_address(const std::string& name, sockaddr_un& sa) {
  return abstract_address(std::string(1, '\0') + "rig-port-" + name, sa);
}

std::string port_serial_socket_name(const std::string& robot_name) { return "rig-port-serial-" + robot_name; }

socklen_t port_serial_socket_address(const std::string& name, sockaddr_un& sa) {
  return abstract_address(std::string(1, '\0') + port_serial_socket_name(name), sa);
}

socklen_t arm_socket_address(const std::string& name, sockaddr_un& sa) {
  return abstract_address(std::string(1, '\0') + "rig-arm-" + name, sa);
}

int connect_local_socket(const sockaddr_un& sa, socklen_t len, int timeout_ms, std::string* error) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
    if (fd < 0) {
      if (error) *error = std::string("socket: ") + std::strerror(errno);
      return -1;
    }
    if (::connect(fd, reinterpret_cast<const sockaddr*>(&sa), len) == 0) return fd;
    const int why = errno;
    ::close(fd);
    if (std::chrono::steady_clock::now() >= deadline) {
      if (error) *error = std::strerror(why);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

}  // namespace rig::control
