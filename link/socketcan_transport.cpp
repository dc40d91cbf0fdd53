#include "link/socketcan_transport.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace rig::link {

namespace {

std::string errno_text(int err) { return std::strerror(err); }

std::vector<can_filter> kernel_filters_of(const std::vector<IdFilter>& filters) {
  std::vector<can_filter> kernel_filters;
  kernel_filters.reserve(filters.size());
  for (const IdFilter& f : filters) {
    can_filter k{};
    if (f.kernel_flags) {
      k.can_id = f.id;
      k.can_mask = f.mask;
    } else if (f.extended) {
      k.can_id = (f.id & CAN_EFF_MASK) | CAN_EFF_FLAG;
      k.can_mask = (f.mask & CAN_EFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
    } else {
      k.can_id = f.id & CAN_SFF_MASK;
      // EFF in the mask: an 11-bit filter never matches a 29-bit id with the same low bits.
      k.can_mask = (f.mask & CAN_SFF_MASK) | CAN_EFF_FLAG;
    }
    kernel_filters.push_back(k);
  }
  return kernel_filters;
}

// An error frame's class bits and controller details into the counters.
void count_error_frame(const can_frame& k, SocketCanCounters& c) {
  ++c.error_frames_received;
  for (std::size_t i = 0; i < kCanErrorClassCount; ++i)
    if (k.can_id & (1u << i)) ++c.error_classes[i];
  if ((k.can_id & CAN_ERR_CRTL) && k.len > 1 && (k.data[1] & CAN_ERR_CRTL_RX_OVERFLOW))
    ++c.controller_rx_overflows;
}

}  // namespace

static_assert(CAN_ERR_TX_TIMEOUT == 1u << 0 && CAN_ERR_LOSTARB == 1u << 1 && CAN_ERR_CRTL == 1u << 2 &&
                  CAN_ERR_PROT == 1u << 3 && CAN_ERR_TRX == 1u << 4 && CAN_ERR_ACK == 1u << 5 &&
                  CAN_ERR_BUSOFF == 1u << 6 && CAN_ERR_BUSERROR == 1u << 7 && CAN_ERR_RESTARTED == 1u << 8,
              "CanErrorClass follows the CAN_ERR_* bit order");

const char* can_error_class_name(CanErrorClass c) {
  static constexpr const char* kNames[kCanErrorClassCount] = {
      "tx-timeout", "lost-arbitration", "controller", "protocol", "transceiver",
      "no-ack", "bus-off", "bus-error", "restarted"};
  const auto i = static_cast<std::size_t>(c);
  return i < kCanErrorClassCount ? kNames[i] : "?";
}

std::string describe_socketcan_counters(const SocketCanCounters& c) {
  std::string s = "sent=" + std::to_string(c.frames_sent) + " would-block=" + std::to_string(c.send_would_block) +
                  " failed=" + std::to_string(c.send_failed) + " receive-failed=" + std::to_string(c.receive_failed) +
                  " received=" + std::to_string(c.frames_received) +
                  " error-frames=" + std::to_string(c.error_frames_received);
  std::string classes;
  for (std::size_t i = 0; i < kCanErrorClassCount; ++i)
    if (c.error_classes[i])
      classes += std::string(classes.empty() ? "" : " ") + can_error_class_name(static_cast<CanErrorClass>(i)) +
                 "=" + std::to_string(c.error_classes[i]);
  if (!classes.empty()) s += " (" + classes + ")";
  if (c.controller_rx_overflows) s += " controller-rx-overflows=" + std::to_string(c.controller_rx_overflows);
  return s + " kernel-dropped=" + std::to_string(c.dropped_by_kernel);
}

SocketCanTransport::SocketCanTransport(const SocketCanOptions& options)
    : interface_(options.interface) {
  open_error_ = open_socket(options);
  if (!open_error_.empty()) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    last_error_ = open_error_;
  }
}

std::string SocketCanTransport::open_socket(const SocketCanOptions& options) {
  const std::string where = "socketcan: interface '" + interface_ + "'";
  if (interface_.empty() || interface_.size() >= IFNAMSIZ)
    return "socketcan: interface name '" + interface_ + "' is empty or longer than " +
           std::to_string(IFNAMSIZ - 1) + " characters";
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) {
    const int err = errno;
    const bool no_can = err == EAFNOSUPPORT || err == EPROTONOSUPPORT;
    return where + ": socket(PF_CAN, SOCK_RAW, CAN_RAW): " + errno_text(err) +
           (no_can ? " (this kernel has no SocketCAN: load can and can-raw, or run inside tools/canvm)" : "");
  }
  const unsigned index = ::if_nametoindex(interface_.c_str());
  if (index == 0) return "socketcan: interface '" + interface_ + "' not found: " + errno_text(errno);

  // Each option: "" when set, else what failed.
  auto set = [&](int level, int name, const void* value, socklen_t size, const char* option) -> std::string {
    if (::setsockopt(fd_, level, name, value, size) == 0) return "";
    return where + ": setsockopt(" + option + "): " + errno_text(errno);
  };
  std::string e;
  if (options.fd) {
    ifreq ifr{};
    std::memcpy(ifr.ifr_name, interface_.c_str(), interface_.size() + 1);
    if (::ioctl(fd_, SIOCGIFMTU, &ifr) != 0) return where + ": SIOCGIFMTU: " + errno_text(errno);
    if (ifr.ifr_mtu != static_cast<int>(CANFD_MTU))
      return where + ": MTU " + std::to_string(ifr.ifr_mtu) + ", not CANFD_MTU " + std::to_string(CANFD_MTU) +
             ": it carries no CAN FD frames (ip link set " + interface_ + " mtu 72)";
    const int on = 1;
    if (!(e = set(SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof(on), "CAN_RAW_FD_FRAMES")).empty()) return e;
  }
  fd_frames_ = options.fd;
  const std::vector<can_filter> kernel_filters = kernel_filters_of(options.filters);
  if (!kernel_filters.empty() &&
      !(e = set(SOL_CAN_RAW, CAN_RAW_FILTER, kernel_filters.data(),
                static_cast<socklen_t>(kernel_filters.size() * sizeof(can_filter)), "CAN_RAW_FILTER")).empty())
    return e;
  const can_err_mask_t err_mask = options.receive_error_frames ? CAN_ERR_MASK : 0;
  if (!(e = set(SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask), "CAN_RAW_ERR_FILTER")).empty()) return e;
  const int own = options.receive_own_frames ? 1 : 0;
  if (!(e = set(SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof(own), "CAN_RAW_RECV_OWN_MSGS")).empty()) return e;
  const int one = 1;
  if (!(e = set(SOL_SOCKET, SO_TIMESTAMP, &one, sizeof(one), "SO_TIMESTAMP")).empty()) return e;
  if (!(e = set(SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof(one), "SO_RXQ_OVFL")).empty()) return e;
  if (options.receive_buffer_bytes > 0) {
    // SO_RCVBUFFORCE (root) may exceed net.core.rmem_max; SO_RCVBUF is capped by it.
    const int& bytes = options.receive_buffer_bytes;
    if (::setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &bytes, sizeof(bytes)) != 0 &&
        !(e = set(SOL_SOCKET, SO_RCVBUF, &bytes, sizeof(bytes), "SO_RCVBUF")).empty())
      return e;
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0)
    return where + ": bind: " + errno_text(errno);
  return "";
}

SocketCanTransport::~SocketCanTransport() {
  if (fd_ >= 0) ::close(fd_);
}

SendResult SocketCanTransport::send(const CanFrame& frame) {
  if (fd_ < 0) {
    ++counters_.send_failed;
    last_error_ = open_error_;
    return SendResult::Failed;
  }
  if (frame.fd ? !fd_frames_ || !fd_len_ok(frame.len) || frame.len > CANFD_MAX_DLEN : frame.len > CAN_MAX_DLEN) {
    ++counters_.send_failed;
    last_error_ = interface_ + ": send: data length " + std::to_string(frame.len) +
                  (frame.fd ? fd_frames_ ? " is no CAN FD length" : ": a CAN FD frame on a socket opened without fd"
                            : " > 8");
    return SendResult::Failed;
  }
  // One canfd_frame for both kinds: a classic frame is its first CAN_MTU bytes (the layouts
  // agree up to the data; can_frame's len8_dlc/padding bytes are zero here).
  canfd_frame k{};
  if (frame.extended) {
    k.can_id = (frame.id & CAN_EFF_MASK) | CAN_EFF_FLAG;
  } else {
    k.can_id = frame.id & CAN_SFF_MASK;
  }
  if (frame.remote) k.can_id |= CAN_RTR_FLAG;
  if (frame.error) k.can_id = (frame.id & CAN_ERR_MASK) | CAN_ERR_FLAG;
  k.len = frame.len;
  static_assert(kFdBrs == CANFD_BRS && kFdEsi == CANFD_ESI, "fd_flags are canfd_frame.flags");
  if (frame.fd) k.flags = static_cast<std::uint8_t>(CANFD_FDF | (frame.fd_flags & (CANFD_BRS | CANFD_ESI)));
  std::memcpy(k.data, frame.data.data(), frame.len);
  const std::size_t size = frame.fd ? CANFD_MTU : CAN_MTU;
  for (;;) {
    const ssize_t n = ::write(fd_, &k, size);
    if (n == static_cast<ssize_t>(size)) {
      ++counters_.frames_sent;
      return SendResult::Sent;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) {
      ++counters_.send_would_block;
      return SendResult::WouldBlock;
    }
    ++counters_.send_failed;
    last_error_ = interface_ + ": send: " + (n < 0 ? errno_text(errno) : "short write");
    return SendResult::Failed;
  }
}

bool SocketCanTransport::receive(CanFrame& out) {
  if (fd_ < 0) return false;
  canfd_frame k{};
  iovec iov{&k, sizeof(k)};
  // Room for SO_TIMESTAMP (timeval) and SO_RXQ_OVFL (u32) control messages.
  alignas(cmsghdr) unsigned char control[CMSG_SPACE(sizeof(timeval)) +
                                         CMSG_SPACE(sizeof(std::uint32_t))];
  for (;;) {
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof(control);
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) {
        // ENETDOWN once when the interface goes down (the socket stays bound to it and
        // receives again when it comes back up).
        ++counters_.receive_failed;
        last_error_ = interface_ + ": receive: " + errno_text(errno);
      }
      return false;
    }
    const bool fd_frame = n == static_cast<ssize_t>(CANFD_MTU);
    if (n != static_cast<ssize_t>(CAN_MTU) && !fd_frame) continue;  // neither kind

    out = CanFrame{};
    out.fd = fd_frame;
    if (fd_frame) out.fd_flags = k.flags & (CANFD_BRS | CANFD_ESI);
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SO_TIMESTAMP) {
        timeval tv{};
        std::memcpy(&tv, CMSG_DATA(c), sizeof(tv));
        out.timestamp_us = static_cast<std::uint64_t>(tv.tv_sec) * 1000000u +
                           static_cast<std::uint64_t>(tv.tv_usec);
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t dropped = 0;
        std::memcpy(&dropped, CMSG_DATA(c), sizeof(dropped));
        counters_.dropped_by_kernel = dropped;
      }
    }
    const std::uint8_t max_len = fd_frame ? CANFD_MAX_DLEN : CAN_MAX_DLEN;
    out.len = k.len > max_len ? max_len : k.len;
    std::memcpy(out.data.data(), k.data, out.len);
    if (k.can_id & CAN_ERR_FLAG) {
      out.error = true;
      out.id = k.can_id & CAN_ERR_MASK;
      can_frame classic{};
      std::memcpy(&classic, &k, CAN_MTU);
      count_error_frame(classic, counters_);
    } else {
      out.extended = (k.can_id & CAN_EFF_FLAG) != 0;
      out.remote = (k.can_id & CAN_RTR_FLAG) != 0;
      out.id = k.can_id & (out.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
      ++counters_.frames_received;
    }
    return true;
  }
}

bool SocketCanTransport::wait_readable(int timeout_ms) const {
  if (fd_ < 0) return false;
  pollfd p{fd_, POLLIN, 0};
  for (;;) {
    const int r = ::poll(&p, 1, timeout_ms);
    if (r < 0 && errno == EINTR) continue;
    return r > 0 && (p.revents & POLLIN) != 0;
  }
}

}  // namespace rig::link
