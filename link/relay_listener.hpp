// RelayListener: a host's listener in front of the application's. Passes every delivery,
// event, drop and heartbeat on unchanged, and says once on stderr that a frame failed its
// MAC (PROTOCOL.md §11): a peer with another key, or a forger on the bus — the one thing
// an operator must hear about an authenticated link at once. HostLink and FleetLink (a
// relay per node) both put one in front of their listeners; derive to watch more.
//
// Memory: the prefix string, at construction; the relay never allocates afterwards.
#pragma once

#include <string>

#include "link/session.hpp"

namespace rig::link {

class RelayListener : public LinkListener {
 public:
  // `inner` must outlive the relay. `who` opens the warning: "link" or "link node 3".
  RelayListener(LinkListener& inner, std::string who) : inner_(inner), who_(std::move(who)) {}
  void on_message(const AppMessage& m) override { inner_.on_message(m); }
  void on_large_message(LargeKind k, std::span<const std::uint8_t> b) override { inner_.on_large_message(k, b); }
  void on_link_event(const LinkEvent& e) override { inner_.on_link_event(e); }
  void on_frame_dropped(const CanFrame& f, FrameError why) override;
  void on_heartbeat(const HeartbeatMsg& hb, std::uint64_t now_us) override { inner_.on_heartbeat(hb, now_us); }
  bool ready_for_message() const override { return inner_.ready_for_message(); }

 private:
  LinkListener& inner_;
  std::string who_;
  bool warned_ = false;
};

}  // namespace rig::link
