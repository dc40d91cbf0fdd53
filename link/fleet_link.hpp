// FleetLink: the planner's end of the sessions with up to 15 control hosts over ONE CAN
// interface (issue 13). One LinkEndpoint per node id, each with its own epochs,
// heartbeats, windows and restart rules (session.hpp), all sending on the shared
// transport; received frames are demultiplexed by the node field of their CAN id
// (can_id.hpp: bits 3..0), so a node's loss, restart or silence never reaches another
// node's session. The transport should carry kPlannerRxFilter (Up frames of every node).
//
// Two control hosts with one node id (PROTOCOL.md §14): the planner watches the epochs in
// the heartbeats each node's session acts on (LinkListener::on_heartbeat: on an
// authenticated fleet only those whose MAC verified, so made-up epochs from anything
// without the key never count). A restarted host comes back with a new epoch and the old
// one falls silent; two live hosts keep sending theirs, so the replaced epoch is heard
// again (kConflictReturns heartbeats) while the newer one is alive (heard within
// link_timeout_us). Then the node is *in conflict*: its endpoint is no longer fed or
// polled (nothing more is handed to either host, neither can confuse the other's session),
// every later frame of it is counted, and the conflict handler gets one message naming
// the node and both epochs. Other nodes go on.
//
// Authenticated (LinkConfig::auth, PROTOCOL.md §11.4 and §14): each node's session MACs its
// frames under its own freshness (the planner's one epoch, that node's host epoch, its own
// counters); the first frame of a node that fails its MAC is reported on stderr (once per
// node), as HostLink does.
//
// Concurrency and time as LinkEndpoint: single-threaded, time passed in [us]. step()
// waits in poll() on the transport's fd (CLOCK_MONOTONIC), like EndpointLoop.
// Memory: fixed at construction (15 endpoint slots, ~11 KiB each: allocate the FleetLink
// itself once, e.g. with make_unique); on_frame(), poll() and step() never allocate, but
// for the one message of a conflict.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "link/can_frame.hpp"
#include "link/can_id.hpp"
#include "link/relay_listener.hpp"
#include "link/session.hpp"

namespace rig::link {

struct FleetLinkCounters {
  std::uint64_t frames_received = 0;
  std::uint64_t frames_not_rig = 0;          // not a rig frame, or a Down frame (not ours)
  std::uint64_t frames_unknown_node = 0;     // a node with no session here
  std::uint64_t frames_conflicted_node = 0;  // a node in conflict: dropped
  std::uint64_t conflicts = 0;               // nodes found claimed by two control hosts
};

// A fleet's sessions as the planning host's code reads them: a FleetLink on its own thread,
// or a ThreadedFleetLink (link_thread.hpp) from the planner's thread under its lock.
class FleetSessions {
 public:
  virtual const Session* session(std::uint8_t node) const = 0;  // nullptr: no session
  virtual bool in_conflict(std::uint8_t node) const = 0;

 protected:
  ~FleetSessions() = default;
};

class FleetLink final : public FleetSessions {
 public:
  static constexpr std::size_t kSlots = kMaxNodeId + 1;  // index = node id; 0 unused
  // Heartbeats of a replaced epoch, heard while the newer one is alive, that make a
  // conflict: one may be a stray frame of a host that has just restarted; two are not.
  static constexpr std::uint32_t kConflictReturns = 2;

  explicit FleetLink(FrameTransport& transport) : transport_(transport) {}
  FleetLink(const FleetLink&) = delete;
  FleetLink& operator=(const FleetLink&) = delete;

  // Opens the session with control host `node`: `config` as for one LinkEndpoint, with
  // role and node set here. "" on success, else why not (a node outside 1..15, a node
  // already open, a config check_config() refuses). `listener` must outlive the FleetLink.
  std::string add_node(std::uint8_t node, LinkListener& listener, LinkConfig config);
  // nullptr for a node without a session.
  LinkEndpoint* endpoint(std::uint8_t node);
  const LinkEndpoint* endpoint(std::uint8_t node) const;

  // Hands the frame to the session of the node in its id (or counts why not).
  void on_frame(const CanFrame& f, std::uint64_t now_us);
  // poll() of every open session not in conflict.
  void poll(std::uint64_t now_us);
  std::uint64_t next_deadline_us(std::uint64_t now_us) const;
  // One round over the real transport: waits at most max_wait_us (less when a session's
  // deadline is due), handles up to 256 frames, polls. Returns the frames handled.
  std::size_t step(std::uint64_t max_wait_us);

  bool in_conflict(std::uint8_t node) const override { return node < kSlots && slots_[node].conflict; }
  const Session* session(std::uint8_t node) const override { return endpoint(node); }
  int fd() const { return transport_.fd(); }  // the transport's socket (-1: none)
  // Called once per node found in conflict, with a message naming it; may allocate.
  void set_conflict_handler(std::function<void(std::uint8_t node, const std::string& message)> h) {
    conflict_handler_ = std::move(h);
  }
  // Called for every frame received, before demultiplexing (candump-like tools).
  void set_frame_hook(std::function<void(const CanFrame&)> hook) { hook_ = std::move(hook); }
  const FleetLinkCounters& counters() const { return counters_; }

 private:
  // In front of the node's listener: its verified heartbeats go to watch_epochs().
  class NodeRelay final : public RelayListener {
   public:
    NodeRelay(FleetLink& fleet, std::uint8_t node, LinkListener& inner)
        : RelayListener(inner, "link node " + std::to_string(node)), fleet_(fleet), node_(node) {}
    void on_heartbeat(const HeartbeatMsg& hb, std::uint64_t now_us) override;

   private:
    FleetLink& fleet_;
    std::uint8_t node_;
  };
  struct Slot {
    std::optional<NodeRelay> relay;  // before the endpoint, which refers to it
    std::optional<LinkEndpoint> endpoint;
    bool conflict = false;
    // The last two distinct epochs heard in this node's heartbeats, newest first, and
    // when each was last heard [us].
    std::array<std::uint16_t, 2> epochs{};
    std::array<std::uint64_t, 2> heard_us{};
    std::uint32_t old_returns = 0;  // heartbeats of epochs[1] heard while epochs[0] lived
  };
  void watch_epochs(std::uint8_t node, Slot& slot, std::uint16_t epoch, std::uint64_t now_us);

  FrameTransport& transport_;
  std::array<Slot, kSlots> slots_{};
  std::function<void(std::uint8_t, const std::string&)> conflict_handler_;
  std::function<void(const CanFrame&)> hook_;
  FleetLinkCounters counters_;
};

}  // namespace rig::link
