#include "hal/port_wire.hpp"
#include "hal/arm_wire.hpp"

#include <cstddef>
#include <cstring>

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

socklen_t arm_socket_address(const std::string& name, sockaddr_un& sa) {
  return abstract_address(std::string(1, '\0') + "rig-arm-" + name, sa);
}

}  // namespace rig::control
