// The Linux addresses of the port and arm wires (port_wire.hpp, arm_wire.hpp): abstract
// Unix sockets, because the CAN test VM cannot bind sockets on its shared filesystem.
// Linux only; the firmware reaches the robot over a UART (port_wire.hpp's stream framing).
#pragma once

#include <sys/socket.h>
#include <sys/un.h>

#include <string>

namespace rig::control {

// The abstract socket "\0rig-port-<name>" (SOCK_SEQPACKET, datagrams) as an address for
// bind/connect: fills `sa` and returns its length, or 0 when the name is too long.
socklen_t port_socket_address(const std::string& name, sockaddr_un& sa);
// "\0rig-port-serial-<name>" (SOCK_STREAM, port_wire.hpp's framing): where QEMU connects
// the firmware's robot UART (-chardev socket,abstract=on).
socklen_t port_serial_socket_address(const std::string& name, sockaddr_un& sa);
// The name QEMU's -chardev socket,path=...,abstract=on takes for it (without the NUL).
std::string port_serial_socket_name(const std::string& robot_name);

// A SOCK_SEQPACKET connection to `sa`, retried every 50 ms for timeout_ms while nobody
// listens there (the serving process may start later). The fd, or -1 with *error set to
// the reason ("socket: ..." or the last connect's strerror text).
int connect_local_socket(const sockaddr_un& sa, socklen_t len, int timeout_ms, std::string* error);

}  // namespace rig::control
