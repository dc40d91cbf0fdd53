// CanFrame and FrameTransport: the seam between the link protocol (codec, session) and
// whatever carries frames — real SocketCAN (socketcan_transport.hpp) or the in-process
// bus for unit tests (inproc_bus.hpp). Both implement FrameTransport; nothing above this
// seam knows which one it talks to.
#pragma once

#include <array>
#include <cstdint>

namespace rig::link {

// One classic CAN frame (8 data bytes max). Value type, no allocation.
struct CanFrame {
  std::uint32_t id = 0;         // 11-bit standard id (bits 0..10), or 29-bit when extended
  bool extended = false;        // 29-bit id
  bool remote = false;          // RTR frame
  bool error = false;           // error frame (id holds CAN_ERR_* class bits)
  std::uint8_t len = 0;         // data length, 0..8
  std::array<std::uint8_t, 8> data{};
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
