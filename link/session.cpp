#include "link/session.hpp"

#include <algorithm>
#include <optional>
#include <string>

namespace rig::link {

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

std::string_view LinkEndpoint::check_config(const LinkConfig& c) {
  if (c.control_host_node < 1 || c.control_host_node > kMaxNodeId)
    return "LinkConfig: control_host_node must be 1..15";
  if (c.local_epoch == 0) return "LinkConfig: local_epoch must not be 0 (0 means unknown on the wire)";
  if (c.heartbeat_interval_us == 0 || c.link_timeout_us == 0 || c.rto_initial_us == 0 ||
      c.tx_retry_initial_us == 0)
    return "LinkConfig: intervals and timeouts must be > 0";
  if (c.rto_max_us < c.rto_initial_us || c.tx_retry_max_us < c.tx_retry_initial_us)
    return "LinkConfig: a back-off cap is below its initial value";
  if (c.rto_min_us == 0 || c.rto_min_us > c.rto_max_us)
    return "LinkConfig: rto_min_us must be > 0 and <= rto_max_us";
  return "";
}

LinkEndpoint::LinkEndpoint(FrameTransport& transport, LinkListener& listener,
                           const LinkConfig& config)
    : transport_(transport), listener_(listener), config_error_(check_config(config)),
      config_(config),
      rto_(config.rto_mode == LinkConfig::RtoMode::Fixed, config.rto_initial_us, config.rto_min_us,
           config.rto_max_us),
      bulk_rto_(rto_) {
  tx_retry_us_ = config_.tx_retry_initial_us;
  bulk_tx_.set_frame_payload(config_.fd ? kFdDataPayload : kDataPayload);
  bulk_rx_.set_frame_payload(config_.fd ? kFdDataPayload : kDataPayload);
}

Direction LinkEndpoint::tx_direction() const {
  return config_.role == Role::Planner ? Direction::Down : Direction::Up;
}
Direction LinkEndpoint::rx_direction() const {
  return config_.role == Role::Planner ? Direction::Up : Direction::Down;
}

std::uint8_t LinkEndpoint::current_tag() const {
  return config_.role == Role::Planner ? session_tag(config_.local_epoch, peer_epoch_)
                                       : session_tag(peer_epoch_, config_.local_epoch);
}

std::uint16_t LinkEndpoint::planner_epoch() const {
  return config_.role == Role::Planner ? config_.local_epoch : peer_epoch_;
}
std::uint16_t LinkEndpoint::host_epoch() const {
  return config_.role == Role::Planner ? peer_epoch_ : config_.local_epoch;
}

// ---- sending -----------------------------------------------------------------------------

SendStatus LinkEndpoint::send(const AppMessage& m, std::uint64_t now_us) {
  if (!config_error_.empty() || !allowed_direction(type_of(m), tx_direction())) return SendStatus::Invalid;
  if (tx_count_ == kTxWindow) {
    ++counters_.window_full;
    return SendStatus::WindowFull;
  }
  CanFrame f;
  const SeqHeader h{0, static_cast<std::uint8_t>(tx_next_ % kSeqModulus)};
  if (encode_app(m, tx_direction(), config_.control_host_node, h, f) != EncodeError::None)
    return SendStatus::Invalid;
  enqueue(f, false, false);
  ++counters_.messages_accepted;
  transmit_window(now_us);
  return SendStatus::Accepted;
}

SendStatus LinkEndpoint::send_large(LargeKind kind, std::span<const std::uint8_t> bytes,
                                    std::uint64_t now_us) {
  if (!config_error_.empty() || bytes.size() > kMaxLargeMessage) return SendStatus::Invalid;
  if (large_in_progress()) {
    ++counters_.window_full;
    return SendStatus::WindowFull;
  }
  bulk_tx_.start(kind, bytes, next_transfer_id_);
  next_transfer_id_ = (next_transfer_id_ + 1) & 0x3;
  large_unacked_ = true;
  start_pending_ = true;
  ++counters_.large_accepted;
  enqueue_start();
  transmit_window(now_us);
  return SendStatus::Accepted;
}

// The start frame takes the next free window slot (now, or when an Ack frees one).
void LinkEndpoint::enqueue_start() {
  if (!start_pending_ || tx_count_ == kTxWindow) return;
  CanFrame f;
  const SeqHeader h{0, static_cast<std::uint8_t>(tx_next_ % kSeqModulus)};
  start_pending_ = false;
  if (encode_segment(bulk_tx_.start_frame(), tx_direction(), config_.control_host_node, h, f) !=
      EncodeError::None) {
    ++counters_.encode_failures;  // a checked config and a checked length: cannot happen
    bulk_tx_.clear();
    large_unacked_ = false;
    return;
  }
  bulk_tx_start_seq_ = tx_next_;
  enqueue(f, true, true);
}

void LinkEndpoint::enqueue(const CanFrame& f, bool large_part, bool large_last) {
  TxSlot& s = tx_[tx_next_ % kTxWindow];
  s = TxSlot{};
  s.frame = f;
  s.in_use = true;
  s.large_part = large_part;
  s.large_last = large_last;
  s.rto_us = rto_.rto_us();
  s.due_us = 0;  // as soon as the session is up
  ++tx_next_;
  ++tx_count_;
}

// The MAC counter of a SegmentData frame (kind bit 2^63) or BlockAck (2^62) of the message
// whose start frame had sequence number `start_seq` (PROTOCOL.md §12.3): n = its frame or
// block number.
std::uint64_t LinkEndpoint::bulk_mac_counter(std::uint64_t kind_bit, std::uint64_t start_seq,
                                             std::size_t n) const {
  return kind_bit + (start_seq << 16) + n;
}
constexpr std::uint64_t kDataMacBit = 1ull << 63;
constexpr std::uint64_t kBlockAckMacBit = 1ull << 62;
// Only in the input of a heartbeat's pairing bits, never of a MAC on the wire.
constexpr std::uint64_t kHeartbeatPairingBit = 1ull << 61;

// The MAC's counter (§11.2): a sequenced frame's unwrapped sequence number, an ack's
// unwrapped next_expected, 0 for a heartbeat (whose payload holds the epochs).
bool LinkEndpoint::transmit(const CanFrame& f, std::uint64_t mac_counter, std::uint64_t now_us) {
  if (!flush_auth(now_us) || !send_now(f, now_us)) return false;
  if (!config_.auth) return true;
  AuthMsg a;
  a.for_code = static_cast<std::uint8_t>(f.id >> wire::kIdCodeShift);
  a.for_low3 = auth_pairing_bits(f, mac_counter);
  a.mac = frame_mac(*config_.auth, f, planner_epoch(), host_epoch(), mac_counter);
  if (encode_auth(a, tx_direction(), config_.control_host_node, auth_tx_) != EncodeError::None) {
    ++counters_.encode_failures;  // cannot happen with a checked config
    return true;
  }
  auth_tx_pending_ = true;
  flush_auth(now_us);  // refused: it goes first at the next transmission, before anything else
  return true;
}

bool LinkEndpoint::flush_auth(std::uint64_t now_us) {
  if (!auth_tx_pending_) return true;
  if (!send_now(auth_tx_, now_us)) return false;
  auth_tx_pending_ = false;
  ++counters_.auth_sent;
  return true;
}

bool LinkEndpoint::send_now(const CanFrame& f, std::uint64_t now_us) {
  SendResult r;
  if (config_.fd && !f.fd) {  // on a CAN FD link every frame is a CAN FD frame (§15)
    CanFrame g = f;
    g.fd = true;
    g.fd_flags = kFdBrs;
    r = transport_.send(g);
  } else {
    r = transport_.send(f);
  }
  if (r == SendResult::Sent) {
    ++counters_.frames_sent;
    tx_retry_us_ = config_.tx_retry_initial_us;
    return true;
  }
  ++(r == SendResult::WouldBlock ? counters_.tx_would_block : counters_.tx_failed);
  tx_blocked_until_us_ = now_us + tx_retry_us_;
  tx_retry_us_ = std::min(tx_retry_us_ * 2, config_.tx_retry_max_us);
  return false;
}

// Sends every slot whose time has come, oldest first; stops at the first refusal (the
// transport is full) and leaves the rest for the retry time. O(kTxWindow).
void LinkEndpoint::transmit_window(std::uint64_t now_us) {
  if (state_ != LinkState::Up || now_us < tx_blocked_until_us_) return;
  const std::uint8_t tag = current_tag();
  for (std::uint64_t seq = tx_base_; seq < tx_next_; ++seq) {
    TxSlot& s = tx_[seq % kTxWindow];
    if (s.acked || now_us < s.due_us) continue;
    // The tag is set at transmission: the peer's epoch may not have been known at send().
    s.frame.data[0] = static_cast<std::uint8_t>((tag << 6) | (s.frame.data[0] & 0x3F));
    s.frame.data[s.frame.len - 1] = frame_crc8(s.frame);
    if (!transmit(s.frame, seq, now_us)) return;
    if (s.sends == 0) s.first_sent_us = now_us;
    if (s.sends > 0) {
      ++counters_.frames_retransmitted;
      if (s.fast) ++counters_.fast_retransmits;
      else s.rto_us = std::min(s.rto_us * 2, config_.rto_max_us);
    }
    s.fast = false;
    ++s.sends;
    s.tx_order = ++tx_order_;
    s.due_us = now_us + s.rto_us;
  }
  transmit_data(now_us);
}

// The SegmentData frames of the current round, after the sequenced frames that were due (so
// a control message never waits behind a block), once the start frame has gone out.
void LinkEndpoint::transmit_data(std::uint64_t now_us) {
  if (!bulk_tx_.active() || start_pending_) return;
  if (bulk_tx_start_seq_ >= tx_base_ && tx_[bulk_tx_start_seq_ % kTxWindow].sends == 0) return;
  while (const auto m = bulk_tx_.peek()) {
    CanFrame f;
    if (encode_segment_data(*m, tx_direction(), config_.control_host_node, f) != EncodeError::None) {
      ++counters_.encode_failures;  // the sender makes only encodable frames: a broken invariant
      bulk_tx_.clear();
      return;
    }
    if (!transmit(f, bulk_mac_counter(kDataMacBit, bulk_tx_start_seq_, bulk_tx_.frame_number(*m)), now_us))
      return;
    ++counters_.data_frames_sent;
    bulk_tx_.sent(now_us, current_bulk_rto_us(), config_.rto_max_us);
  }
}

// ---- receiving ---------------------------------------------------------------------------

void LinkEndpoint::on_frame(const CanFrame& f, std::uint64_t now_us) {
  if (!config_error_.empty()) return;
  ++counters_.frames_received;
  DecodedFrame d;
  const FrameError e = decode_frame(f, d);
  if (e != FrameError::None) return drop(f, e);
  if (d.node != config_.control_host_node || d.direction != rx_direction())
    return drop(f, FrameError::NotForMe);
  if (const auto* a = std::get_if<AuthMsg>(&d.body)) {
    if (!config_.auth) return drop(f, FrameError::UnexpectedMac);
    return handle_auth(f, *a, now_us);
  }
  if (config_.auth) return await_auth(f, d, now_us);
  accept(f, d, now_us);
}

// A frame that passed every check that needs no trust (so dropping it early is safe) is
// acted on once it has met its Auth frame, which its sender sends right after it (a link
// that reorders may deliver the Auth frame first: it then waits for the frame). Up to
// kAuthWaitSlots of each wait, each for kAuthWait_us at most. A MAC check that fails is
// counted as bad-mac and consumes neither side: the frame goes on waiting for its own Auth
// frame and the Auth frame for its own frame, so a forger who sends a frame or an Auth
// frame between a genuine pair, or one that pairs with the next genuine frame, only adds a
// count (PROTOCOL.md §11.3, §11.7). What expires or is pushed out unmet never met its
// partner (a forger's frame without a MAC, a lost frame or Auth frame: the peer's
// retransmission recovers it). At most kAuthWaitSlots MAC computations per frame.
void LinkEndpoint::await_auth(const CanFrame& f, const DecodedFrame& d, std::uint64_t now_us) {
  if (d.type != MsgType::Heartbeat) {
    if (state_ != LinkState::Up) return drop(f, FrameError::NotUp);
    if (d.type != MsgType::SegmentData && d.header.tag != current_tag())
      return drop(f, FrameError::StaleSession);
  }
  expire_auth_waits(now_us);
  bool failed = false;
  for (AuthWait& w : auth_rx_macs_) {
    if (!w.used) continue;
    DecodedFrame ad;
    decode_frame(w.frame, ad);  // passed when it was parked
    const auto& a = std::get<AuthMsg>(ad.body);
    if (!pairs_with(a, f, d)) continue;
    if (mac_verifies(f, d, a)) {
      w = AuthWait{};
      ++counters_.auth_verified;
      return accept(f, d, now_us);
    }
    w.failed = failed = true;
    drop(f, FrameError::BadMac);
  }
  park(auth_rx_frames_, f, failed, FrameError::MissingMac, now_us);
}

void LinkEndpoint::handle_auth(const CanFrame& f, const AuthMsg& a, std::uint64_t now_us) {
  expire_auth_waits(now_us);
  bool failed = false;
  for (AuthWait& w : auth_rx_frames_) {
    if (!w.used) continue;
    DecodedFrame d;
    decode_frame(w.frame, d);  // passed when it was parked
    if (!pairs_with(a, w.frame, d)) continue;
    if (mac_verifies(w.frame, d, a)) {
      const CanFrame waiting = w.frame;
      w = AuthWait{};
      ++counters_.auth_verified;
      return accept(waiting, d, now_us);
    }
    w.failed = failed = true;
    drop(w.frame, FrameError::BadMac);
  }
  park(auth_rx_macs_, f, failed, FrameError::UnexpectedMac, now_us);
}

// Into a free slot, else in place of one that has failed a check, else of the oldest; what
// it replaces is dropped as `if_unmet` unless a failed check has counted it already.
void LinkEndpoint::park(std::array<AuthWait, kAuthWaitSlots>& slots, const CanFrame& f, bool failed,
                        FrameError if_unmet, std::uint64_t now_us) {
  AuthWait* to = &slots[0];
  for (AuthWait& w : slots) {
    if (!w.used) {
      to = &w;
      break;
    }
    if ((w.failed != to->failed) ? w.failed : (w.since_us < to->since_us)) to = &w;
  }
  if (to->used && !to->failed) drop(to->frame, if_unmet);
  *to = AuthWait{f, now_us, true, failed};
}

std::size_t LinkEndpoint::auth_waiting() const {
  std::size_t n = 0;
  for (const auto* slots : {&auth_rx_frames_, &auth_rx_macs_})
    for (const AuthWait& w : *slots) n += w.used ? 1 : 0;
  return n;
}

void LinkEndpoint::expire_auth_waits(std::uint64_t now_us) {
  for (auto* slots : {&auth_rx_frames_, &auth_rx_macs_})
    for (AuthWait& w : *slots) {
      if (!w.used || now_us - w.since_us < kAuthWait_us) continue;
      if (!w.failed)
        drop(w.frame, slots == &auth_rx_frames_ ? FrameError::MissingMac : FrameError::UnexpectedMac);
      w = AuthWait{};
    }
}

// The code must match; so must the low 3 bits of byte 0, except for a heartbeat, whose
// Auth frame carries keyed pairing bits instead (auth_pairing_bits): its byte 0 is the
// epoch, a constant of the session that a forger could aim at.
bool LinkEndpoint::pairs_with(const AuthMsg& a, const CanFrame& f, const DecodedFrame& d) {
  if (a.for_code != static_cast<std::uint8_t>(d.type)) return false;
  return d.type == MsgType::Heartbeat || a.for_low3 == (f.data[0] & 7);
}

// A heartbeat's MAC counter is 0, so its MAC is the same for the whole session; its pairing
// bits are keyed over a count of this end's heartbeats instead, so no one without the key
// can tell them in advance. Every other frame: the low 3 bits of its byte 0.
std::uint8_t LinkEndpoint::auth_pairing_bits(const CanFrame& f, std::uint64_t mac_counter) {
  if ((f.id >> wire::kIdCodeShift) != static_cast<std::uint32_t>(MsgType::Heartbeat)) return f.data[0] & 7;
  const Mac m = frame_mac(*config_.auth, f, planner_epoch(), host_epoch(),
                          mac_counter | kHeartbeatPairingBit | ++heartbeats_authenticated_);  // counter 0
  return m[0] & 7;
}

// The 64-bit counter the sender put into the MAC, rebuilt from the 6 bits on the wire and
// our window (§11.2): sequence numbers relative to rx_next_, acks relative to tx_base_,
// each either ahead of it (new) or up to a window behind (a duplicate, a stale ack).
std::uint64_t LinkEndpoint::rx_mac_counter(const DecodedFrame& d) const {
  if (d.type == MsgType::Heartbeat) return 0;
  if (const auto* m = std::get_if<SegmentDataMsg>(&d.body))
    return bulk_mac_counter(kDataMacBit, bulk_rx_start_seq_, bulk_rx_.frame_number(*m));
  if (const auto* a = std::get_if<BlockAckMsg>(&d.body))
    return bulk_mac_counter(kBlockAckMacBit, bulk_tx_start_seq_, a->block);
  const std::uint64_t base = d.type == MsgType::Ack ? tx_base_ : rx_next_;
  const std::uint64_t diff = (d.header.seq + kSeqModulus - base % kSeqModulus) % kSeqModulus;
  const std::uint64_t behind = kSeqModulus - diff;
  if (diff >= kSeqModulus - kRxWindow && base >= behind) return base - behind;
  return base + diff;
}

bool LinkEndpoint::mac_verifies(const CanFrame& f, const DecodedFrame& d, const AuthMsg& a) const {
  std::uint16_t p = planner_epoch(), h = host_epoch();
  if (const auto* hb = std::get_if<HeartbeatMsg>(&d.body)) {  // the epochs it announces
    p = config_.role == Role::Planner ? hb->peer_epoch : hb->epoch;
    h = config_.role == Role::Planner ? hb->epoch : hb->peer_epoch;
  }
  return mac_equal(frame_mac(*config_.auth, f, p, h, rx_mac_counter(d)), a.mac);
}

void LinkEndpoint::accept(const CanFrame& f, const DecodedFrame& d, std::uint64_t now_us) {
  if (const auto* hb = std::get_if<HeartbeatMsg>(&d.body)) return handle_heartbeat(f, *hb, now_us);
  if (state_ != LinkState::Up) return drop(f, FrameError::NotUp);
  // SegmentData carries no tag: it belongs to the message the last start frame opened.
  if (const auto* m = std::get_if<SegmentDataMsg>(&d.body)) return handle_data(f, *m, now_us);
  if (d.header.tag != current_tag()) return drop(f, FrameError::StaleSession);
  if (const auto* ack = std::get_if<AckMsg>(&d.body)) return handle_ack(f, *ack, now_us);
  if (const auto* ba = std::get_if<BlockAckMsg>(&d.body)) return handle_block_ack(*ba, now_us);
  handle_sequenced(f, d.header.seq, now_us);
}

void LinkEndpoint::handle_heartbeat(const CanFrame& f, const HeartbeatMsg& hb,
                                    std::uint64_t now_us) {
  ++counters_.heartbeats_received;
  listener_.on_heartbeat(hb, now_us);
  if (peer_epoch_ == 0) {
    peer_epoch_ = hb.epoch;
    heartbeat_now_ = true;
    set_state(LinkState::Handshake, now_us);
  } else if (hb.epoch != peer_epoch_) {
    // Serial-number order: only a newer epoch resets a live session; an older one is a stray
    // frame of a previous incarnation unless the link is already down.
    // Authenticated: epochs come from a counter that never wraps under the key, so only a
    // larger one is a restart, even while Down (a replayed heartbeat of an earlier
    // incarnation carries a valid MAC, and must not reset the session).
    const bool newer = config_.auth ? hb.epoch > peer_epoch_
                                    : static_cast<std::int16_t>(hb.epoch - peer_epoch_) > 0;
    if (!newer && (config_.auth || state_ != LinkState::Down))
      return drop(f, FrameError::StaleSession);
    reset_session(hb.epoch);
    heartbeat_now_ = true;
    set_state(LinkState::Handshake, now_us);
  }
  last_heard_us_ = now_us;
  if (hb.peer_epoch == config_.local_epoch) {
    if (state_ != LinkState::Up) {
      heartbeat_now_ = true;  // so the peer sees our confirmation without waiting a period
      set_state(LinkState::Up, now_us);
    }
  } else if (state_ == LinkState::Up) {
    drop(f, FrameError::StaleSession);  // sent before the peer learnt our epoch; delayed
  } else if (state_ == LinkState::Down) {
    set_state(LinkState::Handshake, now_us);
  }
}

void LinkEndpoint::handle_ack(const CanFrame& f, const AckMsg& ack, std::uint64_t now_us) {
  ++counters_.acks_received;
  last_heard_us_ = now_us;
  const std::uint64_t diff = (ack.next_expected + kSeqModulus - tx_base_ % kSeqModulus) % kSeqModulus;
  if (diff > tx_next_ - tx_base_) {
    if (diff >= kSeqModulus - kTxWindow) ++counters_.stale_acks;
    else drop(f, FrameError::OutOfWindow);
    return;
  }
  const std::uint64_t cumulative = tx_base_ + diff;
  // The newest transmission this ack confirms. A slot still missing that was last sent
  // before it was lost (CAN does not reorder), so it is resent now instead of after its
  // RTO; once resent its tx_order is newer, so the same ack cannot trigger it twice.
  std::uint64_t newest_acked = 0;
  // RTT sample: the wait of the newest newly acked transmission, if that frame was sent once
  // (Karn). The newest is the frame whose arrival made the peer send this Ack (or a later
  // one), so its wait is one round trip plus at most the peer's ack delay. An older frame's
  // wait would also hold the time until the next Ack when an earlier Ack was lost: under
  // loss those samples grow with the RTO itself and ratchet it up (issue 12: 3x slower than
  // the fixed RTO at 20 % loss). The ack delay is covered by rto_min_us.
  bool newest_sent_once = false;
  std::uint64_t newest_sent_us = 0;
  auto mark = [&](std::uint64_t seq) {
    TxSlot& s = tx_[seq % kTxWindow];
    if (!s.acked && s.tx_order > newest_acked) {
      newest_acked = s.tx_order;
      newest_sent_once = s.sends == 1 && now_us >= s.first_sent_us;
      newest_sent_us = s.first_sent_us;
    }
    s.acked = true;
  };
  for (std::uint64_t seq = tx_base_; seq < cumulative; ++seq) mark(seq);
  for (unsigned i = 0; i < 16; ++i) {
    const std::uint64_t seq = cumulative + 1 + i;
    if ((ack.selective >> i & 1u) && seq < tx_next_) mark(seq);
  }
  for (std::uint64_t seq = cumulative; seq < tx_next_; ++seq) {
    TxSlot& s = tx_[seq % kTxWindow];
    if (!s.acked && s.sends > 0 && s.tx_order < newest_acked && !s.fast) {
      s.fast = true;
      s.due_us = std::min(s.due_us, now_us);
    }
  }
  if (newest_sent_once) {
    rto_.sample(static_cast<std::uint32_t>(std::min<std::uint64_t>(now_us - newest_sent_us, 0xFFFFFFFFu)));
    ++counters_.rtt_samples;
  }
  while (tx_base_ < tx_next_ && tx_[tx_base_ % kTxWindow].acked) {
    TxSlot& s = tx_[tx_base_ % kTxWindow];
    if (s.large_last) large_unacked_ = false;
    s = TxSlot{};
    ++tx_base_;
    --tx_count_;
  }
  enqueue_start();
}

void LinkEndpoint::handle_block_ack(const BlockAckMsg& a, std::uint64_t now_us) {
  ++counters_.block_acks_received;
  last_heard_us_ = now_us;
  std::optional<std::uint32_t> rtt_us;
  switch (bulk_tx_.on_block_ack(a, now_us, rtt_us)) {
    case BulkSender::AckResult::Stale: ++counters_.stale_acks; break;
    case BulkSender::AckResult::Repair: ++counters_.block_repairs; break;
    case BulkSender::AckResult::Restart: ++counters_.bulk_restarts; break;
    case BulkSender::AckResult::Repeat: case BulkSender::AckResult::NextBlock:
    case BulkSender::AckResult::Done: break;
  }
  if (rtt_us) {
    bulk_rto_.sample(*rtt_us);
    ++counters_.rtt_samples;
  }
}

// Held back while the listener is not ready: the sender's probe brings the frame again.
void LinkEndpoint::handle_data(const CanFrame& f, const SegmentDataMsg& m, std::uint64_t now_us) {
  last_heard_us_ = now_us;
  if (!listener_.ready_for_message()) {
    ++counters_.deliveries_held;
    return;
  }
  bool reply = false;
  const ReassemblyResult r = bulk_rx_.accept(m, reply);
  ++counters_.reassembly[static_cast<std::size_t>(r)];
  if (is_error(r)) drop(f, FrameError::BadSegment);
  if (reply) block_ack_pending_ = true;
  if (r == ReassemblyResult::Complete) {
    ++counters_.large_delivered;
    listener_.on_large_message(bulk_rx_.kind(), bulk_rx_.message());
  }
}

// An Ack is due: at once (a gap, a duplicate, kAckEvery frames waiting) or ack_delay_us after
// the first frame it covers.
void LinkEndpoint::ack_soon(std::uint64_t now_us, bool at_once) {
  if (!ack_pending_) {
    ack_pending_ = true;
    ack_due_us_ = now_us + config_.ack_delay_us;
  }
  if (!at_once) ++unacked_in_order_;
  if (at_once || unacked_in_order_ >= kAckEvery) ack_due_us_ = std::min(ack_due_us_, now_us);
}

// Selective-repeat receive window: seq in [rx_next_, rx_next_+kRxWindow) is new (delivered or
// buffered), seq in [rx_next_-kRxWindow, rx_next_) was delivered already (re-acked, dropped).
void LinkEndpoint::handle_sequenced(const CanFrame& f, std::uint8_t seq6, std::uint64_t now_us) {
  last_heard_us_ = now_us;
  const std::uint64_t diff = (seq6 + kSeqModulus - rx_next_ % kSeqModulus) % kSeqModulus;
  if (diff >= kSeqModulus - kRxWindow) {
    ++counters_.duplicates_dropped;
    ack_soon(now_us, true);  // our Ack was lost or is late: say it again now
    return;
  }
  if (diff >= kRxWindow) return drop(f, FrameError::OutOfWindow);
  ack_soon(now_us, diff != 0);  // a gap: the sender should learn of it at once
  RxSlot& slot = rx_[(rx_next_ + diff) % kRxWindow];
  if (slot.filled) {
    ++counters_.duplicates_dropped;
    return;
  }
  slot = {f, true};
  deliver_in_order(now_us);
}

// Delivers the frame at rx_next_ and everything buffered behind it that is now in order,
// while the listener takes them. True when anything was delivered (the ack must move).
bool LinkEndpoint::deliver_in_order(std::uint64_t now_us) {
  bool any = false;
  while (rx_[rx_next_ % kRxWindow].filled) {
    if (!listener_.ready_for_message()) {
      ++counters_.deliveries_held;
      break;
    }
    RxSlot& next = rx_[rx_next_ % kRxWindow];
    const CanFrame buffered = next.frame;
    next = RxSlot{};
    ++rx_next_;
    // Acknowledged before the listener works on it (refused: poll() sends it when due).
    if (config_.ack_before_delivery && state_ == LinkState::Up && now_us >= tx_blocked_until_us_ &&
        flush_auth(now_us)) {
      ack_pending_ = true;
      send_ack(now_us);
    }
    deliver(buffered);
    any = true;
  }
  return any;
}

void LinkEndpoint::deliver(const CanFrame& f) {
  DecodedFrame d;
  decode_frame(f, d);  // passed before it was accepted
  if (const auto* seg = std::get_if<SegmentMsg>(&d.body)) {
    const ReassemblyResult r = bulk_rx_.open(*seg);
    bulk_rx_start_seq_ = rx_next_ - 1;  // deliver_in_order() has moved past it
    ++counters_.reassembly[static_cast<std::size_t>(r)];
    if (is_error(r)) drop(f, FrameError::BadSegment);
    if (r == ReassemblyResult::Complete) {
      ++counters_.large_delivered;
      listener_.on_large_message(bulk_rx_.kind(), bulk_rx_.message());
    }
    return;
  }
  if (const auto* m = std::get_if<AppMessage>(&d.body)) {
    ++counters_.messages_delivered;
    listener_.on_message(*m);
  }
}

// ---- session state -----------------------------------------------------------------------

void LinkEndpoint::reset_session(std::uint16_t new_peer_epoch) {
  std::uint32_t discarded = large_in_progress() ? 1 : 0;
  for (std::uint64_t seq = tx_base_; seq < tx_next_; ++seq)
    if (!tx_[seq % kTxWindow].large_part) ++discarded;
  tx_.fill(TxSlot{});
  tx_base_ = tx_next_ = 0;
  tx_count_ = 0;
  bulk_tx_.clear();
  large_unacked_ = false;
  start_pending_ = false;
  rx_.fill(RxSlot{});
  rx_next_ = 0;
  ack_pending_ = false;
  unacked_in_order_ = 0;
  bulk_rx_.reset();
  block_ack_pending_ = false;
  peer_epoch_ = new_peer_epoch;
  ++counters_.peer_restarts;
  counters_.messages_discarded += discarded;
  LinkEvent ev;
  ev.kind = LinkEvent::Kind::PeerRestarted;
  ev.peer_epoch = new_peer_epoch;
  ev.discarded_messages = discarded;
  listener_.on_link_event(ev);
}

void LinkEndpoint::set_state(LinkState s, std::uint64_t now_us) {
  if (s == state_) return;
  const LinkState was = state_;
  state_ = s;
  if (s == LinkState::Up) {
    ++counters_.link_up;
    for (auto& slot : tx_) slot.due_us = std::min(slot.due_us, now_us);
    tx_blocked_until_us_ = 0;
    listener_.on_link_event({LinkEvent::Kind::LinkUp, peer_epoch_, 0});
  } else if (was == LinkState::Up) {
    ++counters_.link_down;
    listener_.on_link_event({LinkEvent::Kind::LinkDown, peer_epoch_, 0});
  }
}

void LinkEndpoint::poll(std::uint64_t now_us) {
  if (!config_error_.empty()) return;
  if (config_.auth) expire_auth_waits(now_us);
  if (state_ != LinkState::Down && now_us - last_heard_us_ >= config_.link_timeout_us)
    set_state(LinkState::Down, now_us);
  // A frame the listener held back goes up as soon as it is ready again.
  if (state_ == LinkState::Up && deliver_in_order(now_us)) ack_soon(now_us, true);
  if (state_ == LinkState::Up) bulk_tx_.on_timer(now_us);
  if (now_us < tx_blocked_until_us_ || !flush_auth(now_us)) return;

  if (block_ack_pending_ && state_ == LinkState::Up) {
    const BlockAckMsg a = bulk_rx_.block_ack(current_tag());
    CanFrame f;
    if (encode_block_ack(a, tx_direction(), config_.control_host_node, f) != EncodeError::None) {
      ++counters_.encode_failures;  // the receiver makes only encodable acks
    } else {
      if (!transmit(f, bulk_mac_counter(kBlockAckMacBit, bulk_rx_start_seq_, a.block), now_us)) return;
      ++counters_.block_acks_sent;
    }
    block_ack_pending_ = false;
  }

  if (ack_pending_ && state_ == LinkState::Up && now_us >= ack_due_us_ && !send_ack(now_us)) return;

  if (heartbeat_now_ || now_us >= next_heartbeat_us_) {
    CanFrame f;
    if (encode_heartbeat({config_.local_epoch, peer_epoch_, status_}, tx_direction(),
                         config_.control_host_node, f) != EncodeError::None) {
      ++counters_.encode_failures;  // as for the ack: cannot happen with a checked config
    } else {
      if (!transmit(f, 0, now_us)) return;
      ++counters_.heartbeats_sent;
    }
    heartbeat_now_ = false;
    next_heartbeat_us_ = now_us + config_.heartbeat_interval_us;
  }

  transmit_window(now_us);
}

bool LinkEndpoint::send_ack(std::uint64_t now_us) {
  AckMsg ack{current_tag(), static_cast<std::uint8_t>(rx_next_ % kSeqModulus), 0};
  for (unsigned i = 0; i + 1 < kRxWindow; ++i)
    if (rx_[(rx_next_ + 1 + i) % kRxWindow].filled) ack.selective |= static_cast<std::uint16_t>(1u << i);
  CanFrame f;
  // Encoding fails only on a node outside 1..15, which check_config() refused: counted,
  // never sent.
  if (encode_ack(ack, tx_direction(), config_.control_host_node, f) != EncodeError::None) {
    ++counters_.encode_failures;
  } else {
    if (!transmit(f, rx_next_, now_us)) return false;
    ++counters_.acks_sent;
  }
  ack_pending_ = false;
  unacked_in_order_ = 0;
  return true;
}

std::uint64_t LinkEndpoint::next_deadline_us(std::uint64_t now_us) const {
  if (now_us < tx_blocked_until_us_) return tx_blocked_until_us_;
  if (auth_tx_pending_) return now_us;
  const bool up = state_ == LinkState::Up;
  if (heartbeat_now_ || (block_ack_pending_ && up)) return now_us;
  std::uint64_t t = next_heartbeat_us_;
  if (state_ != LinkState::Down) t = std::min(t, last_heard_us_ + config_.link_timeout_us);
  if (up) {
    if (ack_pending_) t = std::min(t, ack_due_us_);
    for (std::uint64_t seq = tx_base_; seq < tx_next_; ++seq)
      if (!tx_[seq % kTxWindow].acked) t = std::min(t, tx_[seq % kTxWindow].due_us);
    const bool start_sent = !start_pending_ && (bulk_tx_start_seq_ < tx_base_ ||
                                                tx_[bulk_tx_start_seq_ % kTxWindow].sends > 0);
    if (bulk_tx_.peek() && start_sent) return now_us;
    if (const auto due = bulk_tx_.due_us()) t = std::min(t, *due);
  }
  return std::max(t, now_us);
}

}  // namespace rig::link
