#include "link/slcan_transport.hpp"

namespace rig::link {

SendResult SlcanTransport::send(const CanFrame& frame) {
  if (!adapter_.open()) {
    ++counters_.not_open;
    return SendResult::WouldBlock;
  }
  char line[kSlcanMaxLine];
  const std::size_t n = slcan_format(frame, line);
  if (n == 0) {
    ++counters_.unformattable;
    return SendResult::Failed;
  }
  stream_.write({line, n});
  ++counters_.frames_sent;
  return SendResult::Sent;
}

bool SlcanTransport::receive(CanFrame& out) {
  char chunk[kReadChunk];
  while (received_.empty()) {
    const std::size_t n = stream_.read(chunk);
    if (n == 0) return false;
    adapter_.feed({chunk, n}, *this);
  }
  out = received_.front();
  received_.pop_front();
  return true;
}

void SlcanTransport::slcan_transmit(const CanFrame& frame) {
  // Cannot overflow: receive() reads one chunk at a time into an empty ring (kRxFrames).
  received_.push_back(frame);
  ++counters_.frames_received;
}

}  // namespace rig::link
