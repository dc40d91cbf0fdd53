#include "hal/port_wire.hpp"

#include <cstddef>
#include <cstring>

namespace rig::control {

socklen_t port_socket_address(const std::string& name, sockaddr_un& sa) {
  const std::string addr = std::string(1, '\0') + "rig-port-" + name;
  sa = sockaddr_un{};
  sa.sun_family = AF_UNIX;
  if (addr.size() > sizeof(sa.sun_path)) return 0;
  std::memcpy(sa.sun_path, addr.data(), addr.size());
  return static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + addr.size());
}

}  // namespace rig::control
