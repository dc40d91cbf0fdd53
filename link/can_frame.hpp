// CanFrame and FrameTransport: the seam between the link protocol (codec, session) and
// whatever carries frames — real SocketCAN (socketcan_transport.hpp) or the in-process
// bus for unit tests (inproc_bus.hpp). Both implement FrameTransport; nothing above this
// seam knows which one it talks to.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace rig::link {

constexpr std::uint8_t kClassicMaxLen = 8;  // [bytes] classic CAN data
constexpr std::uint8_t kFdMaxLen = 64;      // [bytes] CAN FD data
constexpr std::uint8_t kFdBrs = 0x1;        // CanFrame::fd_flags: bit-rate switch (CANFD_BRS)
constexpr std::uint8_t kFdEsi = 0x2;        // CanFrame::fd_flags: error state (CANFD_ESI)

// The data lengths a CAN FD frame can have (its DLC codes 0..15): 0..8, 12, 16, 20, 24, 32,
// 48, 64.
constexpr bool fd_len_ok(std::size_t n) {
  return n <= 8 || n == 12 || n == 16 || n == 20 || n == 24 || n == 32 || n == 48 || n == 64;
}
// The smallest CAN FD data length >= n (n <= kFdMaxLen): what a frame of n bytes is padded to.
constexpr std::uint8_t fd_len_round_up(std::size_t n) {
  for (std::size_t k = n; k < kFdMaxLen; ++k)
    if (fd_len_ok(k)) return static_cast<std::uint8_t>(k);
  return kFdMaxLen;
}

// One CAN frame: classic (8 data bytes max) or CAN FD (`fd`, 64 max, lengths fd_len_ok).
// Value type, no allocation.
struct CanFrame {
  std::uint32_t id = 0;         // 11-bit standard id (bits 0..10), or 29-bit when extended
  bool extended = false;        // 29-bit id
  bool remote = false;          // RTR frame
  bool error = false;           // error frame (id holds CAN_ERR_* class bits)
  bool fd = false;              // a CAN FD frame (FDF)
  std::uint8_t fd_flags = 0;    // CAN FD only: bit 0 BRS (bit-rate switch), bit 1 ESI, as
                                // canfd_frame.flags and candump's `##F` digit
  std::uint8_t len = 0;         // data length, 0..8 (fd: fd_len_ok, up to 64)
  std::array<std::uint8_t, kFdMaxLen> data{};
  std::uint64_t timestamp_us = 0;  // receive time [us since epoch]; kernel time on SocketCAN
};

enum class SendResult : std::uint8_t {
  Sent,        // handed to the driver/bus
  WouldBlock,  // queue full (ENOBUFS/EAGAIN): nothing was sent; try again later
  Failed,      // the interface is gone or refused the frame; see the transport's last error
};

// Contract: non-blocking. send() never blocks and never drops silently: a frame it does not
// accept is reported as WouldBlock or Failed and the caller keeps it. receive() returns
// false when no frame is ready. fd() is a pollable descriptor (readable when receive()
// may return a frame), or -1 for transports that are polled by calling receive().
class FrameTransport {
 public:
  virtual ~FrameTransport() = default;
  virtual SendResult send(const CanFrame& frame) = 0;
  virtual bool receive(CanFrame& out) = 0;
  virtual int fd() const { return -1; }
};

}  // namespace rig::link
