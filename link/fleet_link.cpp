#include "link/fleet_link.hpp"

#include <poll.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>

#include "link/endpoint_loop.hpp"

namespace rig::link {
namespace {

std::string hex_epoch(std::uint16_t e) {
  char s[8];
  std::snprintf(s, sizeof s, "0x%04x", static_cast<unsigned>(e));
  return s;
}

}  // namespace

std::string FleetLink::add_node(std::uint8_t node, LinkListener& listener, LinkConfig config) {
  if (node < 1 || node > kMaxNodeId)
    return "FleetLink: node must be 1..15, not " + std::to_string(node);
  if (slots_[node].endpoint) return "FleetLink: node " + std::to_string(node) + " is already open";
  config.role = Role::Planner;
  config.control_host_node = node;
  // As HostLink's planner: Acks leave before the listener's work on a message (a fleet
  // re-plan), or the control hosts' RTO would time that work (PROTOCOL.md §12.4).
  config.ack_before_delivery = true;
  config.rto_initial_us = kHostRtoInitial_us;
  if (const std::string_view e = LinkEndpoint::check_config(config); !e.empty())
    return std::string(e) + " (node " + std::to_string(node) + ")";
  slots_[node].relay.emplace(*this, node, listener);
  slots_[node].endpoint.emplace(transport_, *slots_[node].relay, config);
  slots_[node].endpoint->set_status(NodeStatus::Ready);  // as HostLink's: its heartbeats say "ready"
  return "";
}

LinkEndpoint* FleetLink::endpoint(std::uint8_t node) {
  return node < kSlots && slots_[node].endpoint ? &*slots_[node].endpoint : nullptr;
}
const LinkEndpoint* FleetLink::endpoint(std::uint8_t node) const {
  return node < kSlots && slots_[node].endpoint ? &*slots_[node].endpoint : nullptr;
}

void FleetLink::on_frame(const CanFrame& f, std::uint64_t now_us) {
  ++counters_.frames_received;
  const auto id = f.error || f.extended || f.remote ? std::nullopt : decode_can_id(f.id);
  if (!id || id->direction != Direction::Up) {
    ++counters_.frames_not_rig;
    return;
  }
  Slot& slot = slots_[id->node];
  if (!slot.endpoint) {
    ++counters_.frames_unknown_node;
    return;
  }
  if (slot.conflict) {
    ++counters_.frames_conflicted_node;
    return;
  }
  slot.endpoint->on_frame(f, now_us);
}

void FleetLink::NodeRelay::on_heartbeat(const HeartbeatMsg& hb, std::uint64_t now_us) {
  fleet_.watch_epochs(node_, fleet_.slots_[node_], hb.epoch, now_us);
  RelayListener::on_heartbeat(hb, now_us);
}

// Called with the heartbeats the node's endpoint acts on, never with a frame that failed
// (or lacks) its MAC on an authenticated fleet: counting those would let anyone on the bus
// stop a node's session for good with two or three made-up heartbeats.
// epochs[0] is the newest epoch heard on this node, epochs[1] the one it replaced. A
// restart brings a new epoch and the old one falls silent; at most one stray heartbeat of
// it may still arrive after the new one (it was on its way). Two live control hosts keep
// sending both: the replaced epoch is heard again and again while the newer one is alive.
void FleetLink::watch_epochs(std::uint8_t node, Slot& slot, std::uint16_t epoch, std::uint64_t now_us) {
  const std::uint64_t timeout_us = slot.endpoint->config().link_timeout_us;
  if (slot.epochs[0] == epoch) {
    slot.heard_us[0] = now_us;
  } else if (slot.epochs[1] == epoch && epoch != 0) {
    const bool newer_alive = now_us - slot.heard_us[0] < timeout_us;
    slot.old_returns = newer_alive ? slot.old_returns + 1 : 0;
    slot.heard_us[1] = now_us;
  } else {
    slot.epochs = {epoch, slot.epochs[0]};
    slot.heard_us = {now_us, slot.heard_us[0]};
    slot.old_returns = 0;
  }
  if (slot.old_returns < kConflictReturns || slot.conflict) return;
  slot.conflict = true;
  ++counters_.conflicts;
  if (conflict_handler_)
    conflict_handler_(node, "node " + std::to_string(node) + " is claimed by two control hosts: heartbeats with epochs " +
                                hex_epoch(slot.epochs[1]) + " and " + hex_epoch(slot.epochs[0]) +
                                " both keep coming (within " + std::to_string(timeout_us / 1000) +
                                " ms); give each control host its own node id. The planner has stopped this "
                                "node's session: nothing more is sent to or taken from it");
}

void FleetLink::poll(std::uint64_t now_us) {
  for (Slot& s : slots_)
    if (s.endpoint && !s.conflict) s.endpoint->poll(now_us);
}

std::uint64_t FleetLink::next_deadline_us(std::uint64_t now_us) const {
  std::uint64_t next = now_us + EndpointLoop::kMaxStep_us;
  for (const Slot& s : slots_)
    if (s.endpoint && !s.conflict) next = std::min(next, s.endpoint->next_deadline_us(now_us));
  return next;
}

std::size_t FleetLink::step(std::uint64_t max_wait_us) {
  std::uint64_t now = monotonic_now_us();
  const std::uint64_t deadline = next_deadline_us(now);
  std::uint64_t wait_us = std::min(max_wait_us, deadline > now ? deadline - now : 0);
  if (transport_.fd() < 0) wait_us = std::min(wait_us, EndpointLoop::kIdlePoll_us);
  pollfd p{transport_.fd(), POLLIN, 0};
  // Rounded up, as EndpointLoop does, so a deadline under 1 ms away is no busy spin.
  while (::poll(&p, transport_.fd() < 0 ? 0 : 1, static_cast<int>((wait_us + 999) / 1000)) < 0 && errno == EINTR) {
  }
  // One clock read for the frames of this wake-up and the timers (as EndpointLoop::step).
  now = monotonic_now_us();
  std::size_t handled = 0;
  CanFrame f;
  // Bounded per round so a flooded bus cannot starve the sessions' timers.
  for (; handled < 256 && transport_.receive(f); ++handled) {
    if (hook_) hook_(f);
    on_frame(f, now);
  }
  poll(now);
  return handled;
}

}  // namespace rig::link
