// session: LinkEndpoint, one end of a reliable session between the planner and one control
// host over a FrameTransport (PROTOCOL.md §5).
//
// What it gives the application: every AppMessage and large message accepted by send() /
// send_large() is delivered to the peer's listener exactly once, AppMessages in send order,
// large messages in send order among themselves, each at the place of its last segment
// (so control messages sent after send_large() may overtake it; those sent before never
// do) — unless the peer restarts first; then the sender is told how many accepted messages
// were discarded (LinkEvent::PeerRestarted).
// Mechanisms: 6-bit sequence numbers per direction, cumulative + selective acks,
// retransmission on timeout with exponential back-off and early (fast) retransmission of a
// frame a later one overtook, duplicate suppression, a reorder buffer, session epochs
// exchanged in heartbeats, link-down after silence.
//
// Concurrency and time: purely reactive and single-threaded. The owner calls on_frame() for
// each received frame, poll() at least by next_deadline_us(), and send()/send_large()
// whenever it wants. Time is passed in [us, any monotonic origin]; there is no clock inside,
// so tests drive it with a fake clock. Listener callbacks run synchronously inside
// on_frame()/poll(); they may call send()/send_large()/set_status() but never
// on_frame()/poll() of the same endpoint.
//
// Memory: fixed at construction, no allocation ever (under 14 KiB per endpoint; frames hold 64 bytes for CAN FD):
//   kTxWindow sequenced frames in flight, kRxWindow out-of-order frames buffered, one
//   kMaxLargeMessage buffer for the outgoing and one for the incoming large message.
// A full window is reported to the caller (SendStatus::WindowFull), never grown. A frame the
// transport refuses (WouldBlock/Failed) stays in the window and is retried with back-off.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "link/auth.hpp"
#include "link/can_frame.hpp"
#include "link/messages.hpp"
#include "link/rto.hpp"
#include "link/segment.hpp"

namespace rig::link {

constexpr std::size_t kTxWindow = 16;            // sequenced frames in flight per direction
constexpr std::size_t kRxWindow = 16;            // = kTxWindow; 2*16 <= 64 seq numbers
// Authenticated link (PROTOCOL.md §11.3): received frames that may wait for their Auth
// frame at once, and Auth frames that may wait for their frame; and for how long. The wait
// outlasts the sender's longest transmit back-off (tx_retry_max_us, 64 ms), after which its
// Auth frame goes out first, and netem's jitter in the tests; it ends well before the next
// retransmission of a lost frame could need the slot (rto_max_us).
constexpr std::size_t kAuthWaitSlots = 4;
constexpr std::uint64_t kAuthWait_us = 250'000;
constexpr std::size_t kAckEvery = 8;             // in-order frames an Ack may wait for
static_assert(kTxWindow + kRxWindow <= kSeqModulus, "selective repeat needs 2W <= 2^bits");
static_assert(kTxWindow <= 16, "selective ack bitmap has 16 bits");

enum class Role : std::uint8_t { Planner, ControlHost };

struct LinkConfig {
  Role role = Role::Planner;
  std::uint8_t control_host_node = 1;  // 1..15: the session is (planner, this control host)
  // Must differ on every restart of this endpoint and should increase (a boot counter, or
  // time-derived); never 0. An older epoch than the one known is taken as a restart only
  // after the link has gone down (so a stray old frame cannot reset a live session).
  std::uint16_t local_epoch = 1;
  std::uint32_t heartbeat_interval_us = 100'000;  // [us] as ODrive's default
  std::uint32_t link_timeout_us = 500'000;        // [us] silence before LinkDown
  // Retransmission timeout (PROTOCOL.md §12.4): Adaptive = RFC 6298 from measured round
  // trips, within [rto_min_us, rto_max_us], rto_initial_us before the first sample; Fixed =
  // always rto_initial_us (the behaviour before issue 12). Both double per retransmission.
  enum class RtoMode : std::uint8_t { Adaptive, Fixed };
  RtoMode rto_mode = RtoMode::Adaptive;
  std::uint32_t rto_initial_us = 20'000;          // [us] RTO before the first sample
  std::uint32_t rto_min_us = 10'000;              // [us] lower bound (> ack_delay_us + RTT)
  std::uint32_t rto_max_us = 640'000;             // [us] back-off cap (doubling)
  // [us] an in-order frame's Ack may wait this long for more frames to cover (delayed ack);
  // 0 = acknowledge at the next poll().
  std::uint32_t ack_delay_us = 4'000;
  // Set: a sequenced frame's Ack goes out before its message is handed to the listener
  // instead of up to ack_delay_us later, for a host whose listener may block on the message
  // (the planning host: a journal write and a plan search per report), so that the peer's
  // round-trip samples and RTO do not time that work (PROTOCOL.md §12.4). Costs an Ack per
  // delivered frame instead of one per kAckEvery frames or ack_delay_us.
  bool ack_before_delivery = false;
  std::uint32_t tx_retry_initial_us = 1'000;      // [us] first retry after WouldBlock/Failed
  std::uint32_t tx_retry_max_us = 64'000;         // [us] its back-off cap (doubling)
  // Set: the link is authenticated (PROTOCOL.md §11). Every heartbeat, ack and sequenced
  // frame is followed by an Auth frame with its MAC, and a received one is acted on only
  // after its Auth frame verified. local_epoch must then come from next_auth_epoch() (never
  // reused under the key), and a peer epoch counts as a restart only when it is larger.
  std::optional<AuthKey> auth{};
  // CAN FD (PROTOCOL.md §15): every frame goes out as a CAN FD frame and SegmentData
  // carries kFdDataPayload bytes a frame. Both ends must agree (and their transports be
  // opened with SocketCanOptions::fd).
  bool fd = false;
};

// The hosts' RTO before the first round trip is measured (HostLink, FleetLink). A peer
// that has just started answers late (21 ms for the first Ack of a control host starting
// its lockstep, in the VM), and LinkConfig's 20 ms repeated a session's first frames.
// RFC 6298 starts at 1 s; a tenth of that costs a lost first frame 80 ms more, once per
// session.
constexpr std::uint32_t kHostRtoInitial_us = 100'000;

enum class LinkState : std::uint8_t {
  Down,       // no peer heard (or silent for link_timeout_us); heartbeats only
  Handshake,  // peer epoch known, peer has not yet confirmed ours
  Up,         // both epochs confirmed: data flows
};
std::string_view link_state_name(LinkState s);

struct LinkEvent {
  enum class Kind : std::uint8_t {
    LinkUp,         // session (re)established; if after PeerRestarted, resynchronise
    LinkDown,       // peer silent for link_timeout_us; the tx window is kept
    PeerRestarted,  // peer came back with a new epoch: both streams reset to seq 0, the
                    // tx window and any outgoing/incoming large message were discarded
  };
  Kind kind = Kind::LinkUp;
  std::uint16_t peer_epoch = 0;
  // PeerRestarted only: accepted messages dropped unacknowledged (their delivery to the old
  // peer is unknown) — counts AppMessages, a pending large message counts as one.
  std::uint32_t discarded_messages = 0;
};

struct LinkCounters {
  std::uint64_t frames_sent = 0;            // all frames the transport took
  std::uint64_t frames_retransmitted = 0;   // sequenced frames sent more than once
  std::uint64_t fast_retransmits = 0;       // of those, sent early: a later frame was acked
  std::uint64_t data_frames_sent = 0;       // SegmentData frames the transport took
  std::uint64_t data_frames_repeated = 0;   // of those, sent again (lost, probe or repair)
  std::uint64_t block_acks_sent = 0;
  std::uint64_t block_acks_received = 0;
  std::uint64_t block_repairs = 0;          // blocks sent again because their CRC differed
  std::uint64_t bulk_restarts = 0;          // large messages sent again from block 0
  std::uint64_t rtt_samples = 0;            // round trips measured for the RTO
  std::uint64_t tx_would_block = 0;         // transport answered WouldBlock
  std::uint64_t tx_failed = 0;              // transport answered Failed
  std::uint64_t frames_received = 0;        // all frames given to on_frame()
  std::uint64_t messages_accepted = 0;      // send() accepted
  std::uint64_t large_accepted = 0;         // send_large() accepted
  std::uint64_t messages_delivered = 0;     // AppMessages handed to the listener
  std::uint64_t large_delivered = 0;        // large messages handed to the listener
  std::uint64_t duplicates_dropped = 0;     // sequenced frames already received
  std::uint64_t acks_sent = 0;
  std::uint64_t acks_received = 0;
  std::uint64_t heartbeats_sent = 0;
  std::uint64_t heartbeats_received = 0;
  std::uint64_t link_up = 0;
  std::uint64_t link_down = 0;
  std::uint64_t peer_restarts = 0;
  std::uint64_t messages_discarded = 0;     // sum of LinkEvent::discarded_messages
  std::uint64_t window_full = 0;            // send()/send_large() refused for lack of room
  std::uint64_t stale_acks = 0;             // acks older than the window base (harmless)
  std::uint64_t encode_failures = 0;        // own frames that could not be encoded (a bug)
  std::uint64_t auth_sent = 0;              // Auth frames the transport took (authenticated link)
  std::uint64_t auth_verified = 0;          // received frames whose MAC verified
  std::uint64_t deliveries_held = 0;        // on_frame()/poll() calls that found an in-order
                                            // frame waiting and the listener not ready
  std::array<std::uint64_t, kFrameErrorCount> frame_errors{};          // by FrameError
  std::array<std::uint64_t, kReassemblyResultCount> reassembly{};      // by ReassemblyResult
  std::uint64_t frame_errors_total() const;
};

class LinkListener {
 public:
  virtual ~LinkListener() = default;
  virtual void on_message(const AppMessage& m) = 0;
  // The view is valid only during the call.
  virtual void on_large_message(LargeKind kind, std::span<const std::uint8_t> bytes) = 0;
  virtual void on_link_event(const LinkEvent& e) = 0;
  // Every frame the endpoint drops as malformed or stale, with the reason (already counted
  // in LinkCounters::frame_errors). For logging; the default ignores it.
  virtual void on_frame_dropped(const CanFrame& /*frame*/, FrameError /*why*/) {}
  // Every heartbeat the endpoint acts on, before it looks at the epochs (a stale one is
  // reported here too, then dropped): on an authenticated link only those whose MAC
  // verified, so no one without the key can show up here. For watching who speaks for
  // the node (FleetLink's two-hosts check); the default ignores it.
  virtual void on_heartbeat(const HeartbeatMsg& /*hb*/, std::uint64_t /*now_us*/) {}
  // Back-pressure: false while the listener cannot take another message (its own queues
  // are full). The endpoint then holds the next in-order frame in its receive window
  // without acknowledging it (the peer resends it, its window fills, its send() reports
  // WindowFull) and delivers it at the first on_frame() or poll() after this turns true.
  // Acks and heartbeats are still processed, so the listener's own sending can drain.
  // Asked before every delivery; the default always takes.
  virtual bool ready_for_message() const { return true; }
};

// An epoch for a new incarnation from a wall clock [us since the Unix epoch], at 100 ms
// granularity, never 0: it increases across restarts (serial-number order) for restarts up to
// ~54 min apart; beyond that an "older" epoch is still taken once the peer's link times out.
// Two incarnations must never share an epoch: a restart faster than 100 ms needs a persisted
// boot counter instead.
constexpr std::uint16_t epoch_from_clock(std::uint64_t realtime_us) {
  return static_cast<std::uint16_t>((realtime_us / 100'000) % 65535 + 1);
}

enum class SendStatus : std::uint8_t {
  Accepted,    // will be delivered exactly once (or reported discarded on peer restart)
  WindowFull,  // no free slot (or a large message already in progress): try again later
  Invalid,     // wrong direction for this role, or a field out of range; never accepted
};

// What an application does with its end of a session: send, and ask how the session is.
// LinkEndpoint is one (called on its owner's thread); LinkThread (link_thread.hpp) another,
// whose endpoint runs on a thread of its own and whose calls take that thread's lock. The
// planning host's code is written against this, so it runs over either.
struct SessionSnapshot {
  LinkState state = LinkState::Down;
  std::uint16_t local_epoch = 0;
  std::uint16_t peer_epoch = 0;
  std::uint32_t rto_us = 0;  // [us] the sequenced stream's retransmission timeout now
  LinkCounters counters;
};

class Session {
 public:
  virtual SendStatus send(const AppMessage& m, std::uint64_t now_us) = 0;
  virtual SendStatus send_large(LargeKind kind, std::span<const std::uint8_t> bytes,
                                std::uint64_t now_us) = 0;
  virtual LinkState state() const = 0;
  virtual bool large_in_progress() const = 0;
  virtual SessionSnapshot snapshot() const = 0;  // a copy: O(sizeof(LinkCounters))
  bool is_up() const { return state() == LinkState::Up; }

 protected:
  ~Session() = default;  // not owned through this interface
};

class LinkEndpoint final : public Session {
 public:
  // Both references must outlive the endpoint. O(1); sends nothing until poll(). Never
  // throws: a config that check_config() refuses leaves the endpoint inert — config_error()
  // says why, send()/send_large() answer Invalid, on_frame() and poll() do nothing.
  LinkEndpoint(FrameTransport& transport, LinkListener& listener, const LinkConfig& config);
  // "" when `config` is usable, else what is wrong, naming the field (a node outside
  // 1..15, epoch 0, a zero interval or timeout, a back-off cap below its start). A static
  // string: the firmware's endpoint builds it without a heap.
  static std::string_view check_config(const LinkConfig& config);
  std::string_view config_error() const { return config_error_; }

  // O(1). Accepted while Down/Handshake too: the frame goes out once the session is up.
  SendStatus send(const AppMessage& m, std::uint64_t now_us) override;
  // O(len) copy; one large message in flight per direction (WindowFull while one is).
  // Invalid when longer than kMaxLargeMessage.
  SendStatus send_large(LargeKind kind, std::span<const std::uint8_t> bytes,
                        std::uint64_t now_us) override;

  // O(kRxWindow) worst case. Counts and drops anything malformed or stale; may deliver
  // messages and events to the listener. Never transmits (acks go out at the next poll()).
  void on_frame(const CanFrame& f, std::uint64_t now_us);
  // Timers: heartbeat, link timeout, pending acks, (re)transmissions. O(kTxWindow).
  void poll(std::uint64_t now_us);
  // The latest time by which poll() must be called again (now_us if work is pending).
  std::uint64_t next_deadline_us(std::uint64_t now_us) const;

  void set_status(NodeStatus s) { status_ = s; }  // goes out in the next heartbeat
  LinkState state() const override { return state_; }
  std::uint16_t local_epoch() const { return config_.local_epoch; }
  std::uint16_t peer_epoch() const { return peer_epoch_; }
  std::size_t tx_free_slots() const { return kTxWindow - tx_count_; }
  bool large_in_progress() const override { return bulk_tx_.active() || large_unacked_; }
  SessionSnapshot snapshot() const override {
    return {state_, config_.local_epoch, peer_epoch_, rto_.rto_us(), counters_};
  }
  std::uint32_t current_rto_us() const { return rto_.rto_us(); }
  // The wait after a round of SegmentData frames before its probe (PROTOCOL.md §12.4): a
  // tail loss probe's timeout (RFC 8985: 2 SRTT + 1 ms, at most the RTO) from BlockAck round
  // trips, which the peer sends at once (no ack delay in them); the sequenced stream's RTO
  // until the first. A timeout there costs one probe frame, not a round: it may be early.
  std::uint32_t current_bulk_rto_us() const {
    return bulk_rto_.has_sample() ? bulk_rto_.probe_timeout_us() : rto_.rto_us();
  }
  const LinkCounters& counters() const { return counters_; }
  // Authenticated link: received frames and Auth frames waiting for their partner (§11.3).
  std::size_t auth_waiting() const;
  const LinkConfig& config() const { return config_; }
  Direction tx_direction() const;
  Direction rx_direction() const;

 private:
  struct TxSlot {
    CanFrame frame;
    bool in_use = false;
    bool acked = false;
    bool large_last = false;     // last segment of a large message (for discard accounting)
    bool large_part = false;
    bool fast = false;           // retransmit now, without back-off (a later frame got through)
    std::uint32_t sends = 0;     // times the transport took it
    std::uint64_t tx_order = 0;  // transmission counter at its last send
    std::uint64_t first_sent_us = 0;  // for the RTT sample (only of a frame sent once)
    std::uint32_t rto_us = 0;
    std::uint64_t due_us = 0;    // next (re)transmission time
  };
  struct RxSlot {
    CanFrame frame;
    bool filled = false;
  };
  // A received frame waiting for its Auth frame, or an Auth frame waiting for its frame.
  struct AuthWait {
    CanFrame frame;               // the frame, or the Auth frame
    std::uint64_t since_us = 0;   // when it began to wait
    bool used = false;
    bool failed = false;          // a MAC check with it failed (counted then as bad-mac)
  };

  void accept(const CanFrame& f, const DecodedFrame& d, std::uint64_t now_us);
  void await_auth(const CanFrame& f, const DecodedFrame& d, std::uint64_t now_us);
  void handle_auth(const CanFrame& f, const AuthMsg& a, std::uint64_t now_us);
  static bool pairs_with(const AuthMsg& a, const CanFrame& f, const DecodedFrame& d);
  bool mac_verifies(const CanFrame& f, const DecodedFrame& d, const AuthMsg& a) const;
  void park(std::array<AuthWait, kAuthWaitSlots>& slots, const CanFrame& f, bool failed,
            FrameError if_unmet, std::uint64_t now_us);
  void expire_auth_waits(std::uint64_t now_us);
  std::uint8_t auth_pairing_bits(const CanFrame& f, std::uint64_t mac_counter);
  std::uint64_t rx_mac_counter(const DecodedFrame& d) const;
  std::uint16_t planner_epoch() const;
  std::uint16_t host_epoch() const;
  void handle_heartbeat(const CanFrame& f, const HeartbeatMsg& hb, std::uint64_t now_us);
  void handle_ack(const CanFrame& f, const AckMsg& ack, std::uint64_t now_us);
  void handle_sequenced(const CanFrame& f, std::uint8_t seq, std::uint64_t now_us);
  void deliver(const CanFrame& f);
  bool deliver_in_order(std::uint64_t now_us);
  bool send_ack(std::uint64_t now_us);  // the Ack of rx_next_ now; false: transmit refused
  void reset_session(std::uint16_t new_peer_epoch);
  void set_state(LinkState s, std::uint64_t now_us);
  // Sends f and, on an authenticated link, its Auth frame (MAC over f with `mac_counter`).
  bool transmit(const CanFrame& f, std::uint64_t mac_counter, std::uint64_t now_us);
  bool send_now(const CanFrame& f, std::uint64_t now_us);
  bool flush_auth(std::uint64_t now_us);
  void enqueue(const CanFrame& f, bool large_part, bool large_last);
  void enqueue_start();
  void handle_block_ack(const BlockAckMsg& a, std::uint64_t now_us);
  void handle_data(const CanFrame& f, const SegmentDataMsg& m, std::uint64_t now_us);
  void send_acks(std::uint64_t now_us, bool& blocked);
  void transmit_data(std::uint64_t now_us);
  void ack_soon(std::uint64_t now_us, bool at_once);
  std::uint64_t bulk_mac_counter(std::uint64_t kind_bit, std::uint64_t start_seq, std::size_t n) const;
  void transmit_window(std::uint64_t now_us);
  std::uint8_t current_tag() const;
  void drop(const CanFrame& f, FrameError e) {
    ++counters_.frame_errors[static_cast<std::size_t>(e)];
    listener_.on_frame_dropped(f, e);
  }

  FrameTransport& transport_;
  LinkListener& listener_;
  std::string_view config_error_;  // "" = usable (a static string)
  LinkConfig config_;
  NodeStatus status_ = NodeStatus::Starting;
  LinkState state_ = LinkState::Down;
  std::uint16_t peer_epoch_ = 0;  // 0 = never heard
  std::uint64_t last_heard_us_ = 0;
  std::uint64_t next_heartbeat_us_ = 0;
  bool heartbeat_now_ = true;

  // tx: slots indexed by seq % kTxWindow; tx_base_ is the oldest unacked seq (unwrapped).
  std::array<TxSlot, kTxWindow> tx_{};
  std::uint64_t tx_base_ = 0;
  std::uint64_t tx_next_ = 0;
  std::size_t tx_count_ = 0;
  std::uint64_t tx_blocked_until_us_ = 0;
  std::uint64_t tx_order_ = 0;  // counts transmissions of sequenced frames
  std::uint32_t tx_retry_us_ = 0;
  BulkSender bulk_tx_;
  std::uint64_t bulk_tx_start_seq_ = 0;  // unwrapped seq of its start frame
  bool start_pending_ = false;           // its start frame waits for a free window slot
  std::uint8_t next_transfer_id_ = 0;
  bool large_unacked_ = false;  // the last large message's start frame still in the window
  RtoEstimator rto_;       // sequenced frames: samples include the peer's ack delay
  RtoEstimator bulk_rto_;  // SegmentData rounds: samples from BlockAcks only

  // rx: rx_next_ is the next seq to deliver (unwrapped); slots indexed by seq % kRxWindow.
  // The slot of rx_next_ is filled only while the listener holds delivery back.
  std::array<RxSlot, kRxWindow> rx_{};
  std::uint64_t rx_next_ = 0;
  bool ack_pending_ = false;
  std::uint64_t ack_due_us_ = 0;       // when the pending Ack goes out (delayed ack)
  std::size_t unacked_in_order_ = 0;   // in-order frames it covers
  BulkReceiver bulk_rx_;
  std::uint64_t bulk_rx_start_seq_ = 0;
  bool block_ack_pending_ = false;

  // Authenticated link: the Auth frame still to send after the frame it belongs to (the
  // transport refused it), and how many heartbeats this end has authenticated (the keyed
  // pairing bits of their Auth frames, PROTOCOL.md §11.3).
  CanFrame auth_tx_{};
  bool auth_tx_pending_ = false;
  std::uint64_t heartbeats_authenticated_ = 0;
  // Received frames waiting for their Auth frame and Auth frames waiting for their frame
  // (§11.3): kAuthWaitSlots of each, each for at most kAuthWait_us. A check that fails
  // consumes neither side, so a forged frame or Auth frame cannot displace a genuine one.
  std::array<AuthWait, kAuthWaitSlots> auth_rx_frames_{};
  std::array<AuthWait, kAuthWaitSlots> auth_rx_macs_{};

  LinkCounters counters_;
};

}  // namespace rig::link
