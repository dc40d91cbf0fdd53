// SlcanTransport: a FrameTransport whose bus is an slcan serial line to a host (slcan.hpp):
// the firmware control host's link runs over it — its endpoint's frames go to the host as
// the lines an adapter sends for frames it received, and the frames the host transmits
// come to the endpoint — so on the host, slcand and the kernel's slcan driver make the
// line a SocketCAN interface on which this node is like any other (PROTOCOL.md §16).
//
// Contract: as FrameTransport (non-blocking receive; send never drops silently). send()
// answers WouldBlock while the host has not opened the channel (O): an adapter that is
// not open is not on the bus, and the session keeps the frame and retries with back-off.
// The byte stream's write() may block until the line is written (a polled UART).
//
// Memory: fixed — the adapter's line buffer and kRxFrames received frames; no allocation.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "link/can_frame.hpp"
#include "link/slcan.hpp"
#include "util/byte_stream.hpp"
#include "util/fixed_ring.hpp"

namespace rig::link {

// A serial line: non-blocking read, write of whole lines (util/byte_stream.hpp).
using util::ByteStream;

struct SlcanTransportCounters {
  std::uint32_t frames_sent = 0;       // lines written for the endpoint's frames
  std::uint32_t not_open = 0;          // sends refused (WouldBlock) while the channel was closed
  std::uint32_t unformattable = 0;     // frames no slcan line carries (CAN FD, > 8 bytes): Failed
  std::uint32_t frames_received = 0;   // frames the host transmitted, handed to receive()
};

class SlcanTransport final : public FrameTransport, private SlcanPeer {
 public:
  // Bytes taken from the stream per read. The ring of received frames holds what one read
  // can complete: the shortest line is "tIII0\r" (6 bytes), and a line begun in an earlier
  // read may end on the first byte, so 1 + (kReadChunk - 1) / 6 frames at most.
  static constexpr std::size_t kReadChunk = 32;
  static constexpr std::size_t kShortestLine = 6;
  static constexpr std::size_t kRxFrames = 8;
  static_assert(1 + (kReadChunk - 1) / kShortestLine <= kRxFrames);

  explicit SlcanTransport(ByteStream& stream) : stream_(stream) {}
  SendResult send(const CanFrame& frame) override;
  // Reads the stream only while no received frame waits, so the ring never overflows
  // (bytes the host sends meanwhile wait in the line: the serial line's own flow).
  bool receive(CanFrame& out) override;
  int fd() const override { return stream_.fd(); }

  const SlcanAdapter& adapter() const { return adapter_; }
  const SlcanTransportCounters& counters() const { return counters_; }

 private:
  void slcan_reply(std::string_view bytes) override { stream_.write(bytes); }
  void slcan_transmit(const CanFrame& frame) override;

  ByteStream& stream_;
  SlcanAdapter adapter_;
  util::FixedRing<CanFrame, kRxFrames> received_;
  SlcanTransportCounters counters_;
};

}  // namespace rig::link
