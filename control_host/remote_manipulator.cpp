#include "control_host/remote_manipulator.hpp"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "hal/local_socket.hpp"  // connect_local_socket

namespace rig::control {

std::unique_ptr<RemoteManipulator> RemoteManipulator::connect(const std::string& name, int timeout_ms,
                                                              std::string* error) {
  sockaddr_un sa{};
  const socklen_t len = arm_socket_address(name, sa);
  if (len == 0) {
    if (error) *error = "arm name '" + name + "' is too long";
    return nullptr;
  }
  std::string why;
  const int fd = connect_local_socket(sa, len, timeout_ms, &why);
  if (fd < 0) {
    if (error) *error = "no arm '" + name + "' to connect to (" + why + "): is firmware_sim's arm running?";
    return nullptr;
  }
  std::unique_ptr<RemoteManipulator> arm(new RemoteManipulator(fd));
  if (arm->query().status == ArmStatus::Broken) {
    if (error) *error = "arm '" + name + "' does not answer in arm_wire version " + std::to_string(kArmWireVersion);
    return nullptr;
  }
  return arm;
}

RemoteManipulator::~RemoteManipulator() {
  if (fd_ >= 0) ::close(fd_);
}

ArmResult RemoteManipulator::call() {
  if (!broken_) {
    const bool sent = ::send(fd_, &request_, sizeof request_, MSG_NOSIGNAL) == static_cast<ssize_t>(sizeof request_);
    ssize_t n = -1;
    if (sent) {
      do n = ::recv(fd_, &reply_, sizeof reply_, 0);
      while (n < 0 && errno == EINTR);
    }
    broken_ = !sent || n < static_cast<ssize_t>(kArmReplyHeader) || reply_.version != kArmWireVersion ||
              static_cast<std::size_t>(n) != kArmReplyHeader + reply_.facts_length;
  }
  if (broken_) return {ArmStatus::Broken, false, 0, {}};
  return {reply_.status, reply_.applied != 0, reply_.last, std::string_view(reply_.facts, reply_.facts_length)};
}

ArmResult RemoteManipulator::apply(std::uint32_t primitive, std::string_view action) {
  request_ = ArmRequest{};
  request_.op = ArmOp::Apply;
  request_.primitive = primitive;
  const std::size_t n = std::min(action.size(), kMaxArmActionText);
  request_.action_length = static_cast<std::uint8_t>(n);
  std::memcpy(request_.action, action.data(), n);
  if (n < action.size()) return {ArmStatus::Unknown, false, 0, {}};  // cannot be named on the wire
  return call();
}

ArmResult RemoteManipulator::query() {
  request_ = ArmRequest{};
  request_.op = ArmOp::Query;
  return call();
}

}  // namespace rig::control
