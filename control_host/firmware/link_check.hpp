// LinkCheck: the firmware's link node before the action source is ported (issue 27): the
// control host's side of the link session (link::LinkEndpoint, role ControlHost) over the
// slcan line, with an application that answers the protocol as the control host does in
// kind but executes nothing — on LinkUp it asks for actions (ActionRequest), and each
// ActionAssign is answered at once with an ExecReport "ok, standing at the assigned
// state's cell" and, when the inbox it keeps runs dry, a new request. A host test holds the
// session to the planner's endpoint on the kernel's slcan interface (exactly once, in
// order, under loss). Board-agnostic; the same code builds for Linux.
//
// Memory: fixed (an outbox of kOutbox messages); no allocation. Single thread.
#pragma once

#include <cstdint>

#include "link/session.hpp"
#include "util/fixed_ring.hpp"

namespace rig::firmware {

struct LinkCheckStats {
  std::uint32_t link_ups = 0;
  std::uint32_t assigns = 0;          // ActionAssign messages delivered
  std::uint32_t out_of_order = 0;     // assigns whose id was not the last one + 1
  std::uint32_t requests = 0;         // ActionRequest messages sent
  std::uint32_t reports = 0;          // ExecReport messages sent
  std::uint32_t restarts = 0;         // PeerRestarted events
};

class LinkCheck final : public link::LinkListener {
 public:
  // Messages waiting for the session window: a report per assign the session may deliver
  // between two pumps (its receive window) and a request.
  static constexpr std::size_t kOutbox = link::kRxWindow + 2;

  void attach(link::LinkEndpoint& endpoint) { endpoint_ = &endpoint; }
  void on_message(const link::AppMessage& m) override;
  void on_large_message(link::LargeKind, std::span<const std::uint8_t>) override {}
  void on_link_event(const link::LinkEvent& e) override;
  bool ready_for_message() const override { return outbox_.size() + 2 <= kOutbox; }
  // Sends what the outbox holds, as far as the window allows.
  void pump(std::uint64_t now_us);
  const LinkCheckStats& stats() const { return stats_; }
  std::uint16_t last_id() const { return last_id_; }

 private:
  void queue(const link::AppMessage& m);

  link::LinkEndpoint* endpoint_ = nullptr;
  util::FixedRing<link::AppMessage, kOutbox> outbox_;
  bool have_id_ = false;
  std::uint16_t last_id_ = 0;
  LinkCheckStats stats_;
};

}  // namespace rig::firmware
