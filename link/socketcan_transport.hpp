// SocketCanTransport: FrameTransport over a Linux CAN_RAW socket bound to one named
// interface (vcan0, vxcan0, can0, ...). Classic CAN (8 data bytes); with `fd`, CAN FD as
// well (CAN_RAW_FD_FRAMES: 64 data bytes, sent with bit-rate switch; the interface's MTU
// must be CANFD_MTU, 72: `ip link set IF mtu 72`, checked at open).
//
// Contract:
// - Non-blocking. fd() is pollable (POLLIN when receive() may return a frame).
// - send(): Sent when the kernel took the frame; WouldBlock on EAGAIN/ENOBUFS (socket or
//   driver queue full; nothing was sent, the caller keeps the frame and backs off);
//   Failed on anything else (interface down or gone), with last_error() saying why.
// - receive(): one frame per call; timestamp_us is the kernel's receive time
//   (SO_TIMESTAMP, CLOCK_REALTIME); error frames (CAN_ERR_FLAG) come out with
//   CanFrame::error set, id = the CAN_ERR_* class bits, data = the kernel's details.
// - Receive filters run in the kernel (the rig's: to_id_filter(kPlannerRxFilter), ...): only ids matching one of the filters (plus error
//   frames, when enabled) reach the socket; an empty filter list accepts every id.
// - The constructor never throws: when the socket cannot be made (no CAN in the kernel,
//   no such interface, a refused option) is_open() is false and open_error() names the
//   interface and the errno text; such a transport sends nothing (Failed) and receives
//   nothing. Check is_open() after constructing.
// - Counters count what the socket saw; dropped_by_kernel is the kernel's count of frames
//   dropped because this socket's receive buffer was full (SO_RXQ_OVFL).
// Memory: no allocation after construction; receive()/send() are one syscall each.
// Not thread-safe: one owner polls and calls it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "link/can_frame.hpp"
#include "link/can_id.hpp"

namespace rig::link {

// Accept a received id when (received_id & mask) == (id & mask). For 11-bit filters the
// mask covers bits 0..10; an extended filter matches 29-bit ids only. kernel_flags: id and
// mask are struct can_filter values (CAN_EFF_FLAG/CAN_RTR_FLAG bits included) and go to
// CAN_RAW_FILTER unchanged, as can_id.hpp's RxFilter constants are written.
struct IdFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
  bool extended = false;
  bool kernel_flags = false;
};

// The rig's filters (can_id.hpp: kRigRxFilter, kPlannerRxFilter, control_host_rx_filter).
constexpr IdFilter to_id_filter(RxFilter f) {
  return IdFilter{.id = f.id, .mask = f.mask, .extended = false, .kernel_flags = true};
}

struct SocketCanOptions {
  std::string interface{};          // e.g. "vcan0"
  std::vector<IdFilter> filters{};  // empty: accept all ids
  bool receive_error_frames = true;  // CAN_RAW_ERR_FILTER = CAN_ERR_MASK
  bool receive_own_frames = false;   // CAN_RAW_RECV_OWN_MSGS (echo of our own sends)
  int receive_buffer_bytes = 0;      // SO_RCVBUFFORCE, else SO_RCVBUF (capped by rmem_max); 0: default
  bool fd = false;                   // CAN FD frames too (CAN_RAW_FD_FRAMES; interface MTU 72)
};

// The classes of a CAN error frame: the CAN_ERR_* bits of its id (linux/can/error.h), in
// bit order. One error frame may carry several.
enum class CanErrorClass : std::uint8_t {
  TxTimeout, LostArbitration, Controller, Protocol, Transceiver, NoAck, BusOff, BusError,
  Restarted, Count
};
constexpr std::size_t kCanErrorClassCount = static_cast<std::size_t>(CanErrorClass::Count);
const char* can_error_class_name(CanErrorClass c);  // "tx-timeout", "bus-off", ...

struct SocketCanCounters {
  std::uint64_t frames_sent = 0;
  std::uint64_t send_would_block = 0;   // EAGAIN/ENOBUFS answers: socket or driver queue full
  std::uint64_t send_failed = 0;        // anything else, e.g. ENETDOWN (controller down)
  std::uint64_t receive_failed = 0;     // recvmsg errors, e.g. ENETDOWN when it went down
  std::uint64_t frames_received = 0;    // data and remote frames
  std::uint64_t error_frames_received = 0;
  std::uint64_t error_classes[kCanErrorClassCount] = {};  // per class, from those frames
  std::uint64_t controller_rx_overflows = 0;  // CAN_ERR_CRTL with CAN_ERR_CRTL_RX_OVERFLOW
  std::uint64_t dropped_by_kernel = 0;  // SO_RXQ_OVFL: receive-queue overflow, cumulative
};

// The non-zero counters on one line, e.g. "sent=120 would-block=3 failed=0 received=118
// error-frames=2 (bus-off=1 restarted=1) kernel-dropped=0".
std::string describe_socketcan_counters(const SocketCanCounters& c);

class SocketCanTransport final : public FrameTransport {
 public:
  explicit SocketCanTransport(const SocketCanOptions& options);
  explicit SocketCanTransport(const std::string& interface)
      : SocketCanTransport(SocketCanOptions{.interface = interface}) {}
  ~SocketCanTransport() override;
  SocketCanTransport(const SocketCanTransport&) = delete;
  SocketCanTransport& operator=(const SocketCanTransport&) = delete;

  SendResult send(const CanFrame& frame) override;
  bool receive(CanFrame& out) override;
  int fd() const override { return fd_; }

  // Blocks in poll() until a frame is ready or timeout_ms passes; true when ready.
  bool wait_readable(int timeout_ms) const;

  bool is_open() const { return fd_ >= 0; }
  // Why the constructor could not open the socket ("" when it did).
  const std::string& open_error() const { return open_error_; }
  const std::string& interface() const { return interface_; }
  const SocketCanCounters& counters() const { return counters_; }
  // Text of the last Failed send or receive error ("vcan0: send: Network is down").
  const std::string& last_error() const { return last_error_; }

 private:
  std::string interface_;
  int fd_ = -1;
  bool fd_frames_ = false;  // opened with SocketCanOptions::fd
  SocketCanCounters counters_;
  std::string last_error_;
  std::string open_error_;

  std::string open_socket(const SocketCanOptions& options);  // "" or what failed
};

}  // namespace rig::link
