#include "link/session.hpp"

namespace rig::link {

// Implementation in progress; the API in session.hpp is fixed.

std::string_view link_state_name(LinkState s) {
  switch (s) {
    case LinkState::Down: return "down";
    case LinkState::Handshake: return "handshake";
    case LinkState::Up: return "up";
  }
  return "?";
}

std::uint64_t LinkCounters::frame_errors_total() const {
  std::uint64_t n = 0;
  for (std::size_t i = 1; i < frame_errors.size(); ++i) n += frame_errors[i];
  return n;
}

LinkEndpoint::LinkEndpoint(FrameTransport& transport, LinkListener& listener,
                           const LinkConfig& config)
    : transport_(transport), listener_(listener), config_(config) {}

Direction LinkEndpoint::tx_direction() const {
  return config_.role == Role::Planner ? Direction::Down : Direction::Up;
}
Direction LinkEndpoint::rx_direction() const {
  return config_.role == Role::Planner ? Direction::Up : Direction::Down;
}

SendStatus LinkEndpoint::send(const AppMessage&, std::uint64_t) { return SendStatus::WindowFull; }
SendStatus LinkEndpoint::send_large(LargeKind, std::span<const std::uint8_t>, std::uint64_t) {
  return SendStatus::WindowFull;
}
void LinkEndpoint::on_frame(const CanFrame&, std::uint64_t) {}
void LinkEndpoint::poll(std::uint64_t) {}
std::uint64_t LinkEndpoint::next_deadline_us(std::uint64_t now_us) const { return now_us; }

}  // namespace rig::link
