// Two link endpoints over real SocketCAN, watched by `candump -L` (label can).
//
// The planner sits on rigvx0 and the control host on rigvx1, the two ends of a vxcan pair
// (a cable). netem drops 30% of what rigvx0 transmits, so planner -> control host frames
// are lost on the way while the reverse direction is clean. candump listens on both ends:
// a frame the planner sent shows up on rigvx0 (the CAN core's loopback) and, unless netem
// dropped it, again on rigvx1. The test then asserts on the captured log only:
//   - every frame decodes, with the id and length PROTOCOL.md gives for its type;
//   - first transmissions of the planner's sequenced frames carry consecutive sequence
//     numbers (mod 64), and every one of them eventually arrived at rigvx1;
//   - some frame was dropped (on rigvx0, not on rigvx1) and its retransmission arrived, and
//     the log's copies agree with the planner's retransmission counter;
//   - heartbeats from both ends come, no more often than the configured interval on the
//     endpoint's own clock allows.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>

#include "link/messages.hpp"
#include "link/session.hpp"
#include "tests/can_test_support.hpp"

namespace rig::link {
namespace {

constexpr std::uint8_t kNode = 3;
constexpr std::uint32_t kHeartbeat_us = 100'000;  // [us] LinkConfig default, as ODrive
constexpr int kActions = 40;
constexpr std::size_t kLargeBytes = 300;  // one map update: a start frame + 43 SegmentData

// Frame lengths per message type, from PROTOCOL.md §2.1/§3 (written out here, not taken from the
// codec, so the test checks the codec against the spec). 0 = Segment, checked separately.
std::uint8_t spec_length(MsgType t) {
  switch (t) {
    case MsgType::Ack: return 4;
    case MsgType::Cancel: return 5;
    case MsgType::CancelConfirm: return 6;
    case MsgType::ActionAssign: return 8;
    case MsgType::ActionRequest: return 4;
    case MsgType::ExecReport: return 8;
    case MsgType::ResyncState: return 8;
    case MsgType::Heartbeat: return 6;
    case MsgType::Segment: return 8;  // the start frame (§12.1)
    case MsgType::BlockAck: return 8;
    case MsgType::SegmentData: return 0;  // 2..8, checked separately
    case MsgType::Auth: return 8;  // §11: only with --auth-key-file
  }
  return 0;
}

// Ids for node n from PROTOCOL.md §2.1's table (base + n), again written out from the spec.
std::uint32_t spec_id(MsgType t, Direction d, std::uint8_t n) {
  const bool up = d == Direction::Up;
  switch (t) {
    case MsgType::Ack: return (up ? 0x010u : 0x000u) + n;
    case MsgType::Cancel: return 0x020u + n;
    case MsgType::CancelConfirm: return 0x050u + n;
    case MsgType::ActionAssign: return 0x100u + n;
    case MsgType::ActionRequest: return 0x130u + n;
    case MsgType::ExecReport: return 0x150u + n;
    case MsgType::ResyncState: return 0x170u + n;
    case MsgType::Heartbeat: return (up ? 0x210u : 0x200u) + n;
    case MsgType::Segment: return (up ? 0x310u : 0x300u) + n;
    case MsgType::Auth: return (up ? 0x090u : 0x080u) + n;
    case MsgType::BlockAck: return (up ? 0x070u : 0x060u) + n;
    case MsgType::SegmentData: return (up ? 0x3F0u : 0x3E0u) + n;
  }
  return 0xFFFFFFFF;
}

struct Collector final : LinkListener {
  std::vector<AppMessage> messages;
  std::vector<std::uint8_t> large;
  int link_downs = 0, restarts = 0;
  void on_message(const AppMessage& m) override { messages.push_back(m); }
  void on_large_message(LargeKind, std::span<const std::uint8_t> b) override {
    large.assign(b.begin(), b.end());
  }
  void on_link_event(const LinkEvent& e) override {
    if (e.kind == LinkEvent::Kind::LinkDown) ++link_downs;
    if (e.kind == LinkEvent::Kind::PeerRestarted) ++restarts;
  }
};

using Bytes = std::array<std::uint8_t, 9>;  // len + data: a frame's identity on the wire
Bytes key_of(const CanFrame& f) {
  Bytes k{};
  k[0] = f.len;
  std::copy_n(f.data.begin(), 8, k.begin() + 1);
  return k;
}

std::uint64_t abs_diff_us(std::uint64_t a, std::uint64_t b) { return a > b ? a - b : b - a; }

TEST(LinkOverSocketCan, CandumpShowsIdsSequencesRetransmissionAndHeartbeats) {
  RIG_REQUIRE_CAN("vcan0");
  test::ScopedLink links;
  ASSERT_TRUE(links.add_vxcan_pair("rigvx0", "rigvx1")) << "cannot make a vxcan pair";
  ASSERT_EQ(test::sh("tc qdisc add dev rigvx0 root netem loss 30%"), 0);

  const std::string log_path = test::scratch_path("rig-link-candump.log");
  test::CandumpCapture capture({"rigvx0", "rigvx1"}, log_path);
  ASSERT_TRUE(capture.started());

  SocketCanTransport planner_can(SocketCanOptions{
      .interface = "rigvx0", .filters = {to_id_filter(kPlannerRxFilter)}});
  SocketCanTransport host_can(SocketCanOptions{
      .interface = "rigvx1", .filters = {to_id_filter(control_host_rx_filter(kNode))}});
  Collector planner_rx, host_rx;
  // Link timeout generous for the slow VM; retransmission timers as configured by default.
  LinkConfig pc{.role = Role::Planner, .control_host_node = kNode, .local_epoch = 100,
                .heartbeat_interval_us = kHeartbeat_us, .link_timeout_us = 3'000'000};
  LinkConfig hc = pc;
  hc.role = Role::ControlHost;
  hc.local_epoch = 200;
  LinkEndpoint planner(planner_can, planner_rx, pc);
  LinkEndpoint host(host_can, host_rx, hc);
  // Before the endpoints' first poll: every clock reading they act on comes after it.
  const std::uint64_t loop_start_us = monotonic_now_us();
  EndpointLoop loop;
  loop.add(planner, planner_can);
  loop.add(host, host_can);

  ASSERT_TRUE(loop.run_until([&] { return planner.is_up() && host.is_up(); }, 30'000'000))
      << "session did not come up over the lossy vxcan pair";

  std::vector<std::uint8_t> map_update(kLargeBytes);
  for (std::size_t i = 0; i < kLargeBytes; ++i) map_update[i] = static_cast<std::uint8_t>(i ^ 0x5A);
  bool large_accepted = false;
  int assigned = 0;
  std::size_t answered = 0;
  const bool all_done = loop.run_until(
      [&] {
        const std::uint64_t now = monotonic_now_us();
        if (!large_accepted) {
          large_accepted =
              planner.send_large(LargeKind::MapUpdate, map_update, now) == SendStatus::Accepted;
        }
        while (assigned < kActions) {
          const ActionAssignMsg m{.action_id = static_cast<ActionId>(assigned),
                                  .action = route::Action::GoAhead,
                                  .state = {assigned % 50, 2, route::Dir::E}};
          if (planner.send(m, now) != SendStatus::Accepted) break;
          ++assigned;
        }
        while (answered < host_rx.messages.size()) {
          const auto& a = std::get<ActionAssignMsg>(host_rx.messages[answered]);
          if (host.send(ExecReportMsg{.action_id = a.action_id}, now) != SendStatus::Accepted) break;
          ++answered;
        }
        return planner_rx.messages.size() == static_cast<std::size_t>(kActions) &&
               host_rx.large.size() == kLargeBytes;
      },
      120'000'000);
  // Idle time for a run of heartbeats, then let the last acks settle.
  loop.run_for(15 * kHeartbeat_us);
  const std::string log = capture.stop();
  std::remove(log_path.c_str());

  ASSERT_TRUE(all_done) << "not everything was delivered: " << planner_rx.messages.size()
                        << " reports, large " << host_rx.large.size() << " bytes";
  EXPECT_EQ(host_rx.large, map_update);
  EXPECT_EQ(planner_rx.link_downs + host_rx.link_downs, 0);
  EXPECT_EQ(planner_rx.restarts + host_rx.restarts, 0);

  std::vector<std::string> storage;
  const auto records = test::parse_log(log, storage);
  ASSERT_GT(records.size(), 100u) << "candump captured too little:\n" << log.substr(0, 2000);

  // --- ids and lengths; split by interface and direction --------------------------------
  struct Seen {
    std::uint64_t ts_us;
    bool at_planner_end;  // rigvx0
    CanFrame frame;
    DecodedFrame decoded;
  };
  std::vector<Seen> seen;
  for (const CandumpRecord& r : records) {
    DecodedFrame d;
    const FrameError e = decode_frame(r.frame, d);
    ASSERT_EQ(e, FrameError::None) << "undecodable frame in the log: " << to_candump_line(r);
    EXPECT_EQ(d.node, kNode);
    EXPECT_EQ(r.frame.id, spec_id(d.type, d.direction, kNode)) << to_candump_line(r);
    EXPECT_EQ(r.frame.id & kRigIdBit, 0u) << "rig frames keep id bit 10 clear";
    if (d.type == MsgType::SegmentData) {
      // 8 bytes, but the message's last frame: 1 + its share of the kLargeBytes (§12.1).
      EXPECT_TRUE(r.frame.len == 8 || r.frame.len == 1 + (kLargeBytes - 7 * ((kLargeBytes + 6) / 7 - 1)))
          << to_candump_line(r);
    } else {
      EXPECT_EQ(r.frame.len, spec_length(d.type)) << msg_type_name(d.type) << ": " << to_candump_line(r);
    }
    seen.push_back(Seen{r.timestamp_us, r.interface == "rigvx0", r.frame, d});
  }
  std::sort(seen.begin(), seen.end(), [](const Seen& a, const Seen& b) { return a.ts_us < b.ts_us; });
  std::set<std::uint32_t> ids;
  for (const Seen& s : seen) ids.insert(s.frame.id);
  for (std::uint32_t id : {0x103u, 0x153u, 0x203u, 0x213u, 0x003u, 0x013u, 0x303u, 0x3E3u, 0x073u}) {
    EXPECT_TRUE(ids.count(id)) << "no frame with id " << std::hex << id << " in the log";
  }

  // --- planner's sequenced frames: first transmissions in sequence order ------------------
  auto sequenced = [](const DecodedFrame& d) {
    return d.type != MsgType::Heartbeat && d.type != MsgType::Ack && d.type != MsgType::BlockAck &&
           d.type != MsgType::SegmentData;  // the last two travel beside the stream (§12)
  };
  std::map<Bytes, std::vector<const Seen*>> copies_sent, copies_arrived;
  std::vector<std::uint8_t> first_seqs;
  for (const Seen& s : seen) {
    if (s.decoded.direction != Direction::Down || !sequenced(s.decoded)) continue;
    const Bytes k = key_of(s.frame);
    if (s.at_planner_end) {
      if (copies_sent[k].empty()) first_seqs.push_back(s.decoded.header.seq);
      copies_sent[k].push_back(&s);
    } else {
      copies_arrived[k].push_back(&s);
    }
  }
  // kActions assignments + the map update's start frame (its payload is in SegmentData).
  EXPECT_EQ(first_seqs.size(), static_cast<std::size_t>(kActions) + 1);
  for (std::size_t i = 1; i < first_seqs.size(); ++i) {
    EXPECT_EQ(first_seqs[i], (first_seqs[i - 1] + 1) % kSeqModulus) << "first transmission " << i;
  }
  EXPECT_EQ(first_seqs.empty() ? -1 : first_seqs[0], 0) << "a fresh session starts at seq 0";

  // --- drops and retransmissions -----------------------------------------------------------
  std::size_t extra_copies = 0, dropped_then_delivered = 0, copies_total = 0, arrived_total = 0;
  for (const auto& [k, sent] : copies_sent) {
    const auto& arrived = copies_arrived[k];
    EXPECT_FALSE(arrived.empty()) << "a sequenced frame never reached the control host";
    extra_copies += sent.size() - 1;
    copies_total += sent.size();
    arrived_total += arrived.size();
    EXPECT_LE(arrived.size(), sent.size()) << "more arrivals than transmissions";
    // The first copy was dropped when no arrival belongs to it. An arrival belongs to the copy
    // whose send it is nearest to: the peer gets a copy within microseconds of its send, while
    // copies are a retransmission timeout apart. Not "arrived before the second send": can_send()
    // hands the frame to the qdisc (netem, then vxcan, which stamps the peer's copy) before it
    // loops the echo back to rigvx0's sockets, so an arrival can be stamped a few microseconds
    // *before* the echo of its own send, and the order of the two stamps is a race.
    if (sent.size() >= 2 && !arrived.empty()) {
      bool first_copy_arrived = false;
      for (const Seen* a : arrived) {
        std::size_t nearest = 0;
        for (std::size_t i = 1; i < sent.size(); ++i) {
          if (abs_diff_us(a->ts_us, sent[i]->ts_us) < abs_diff_us(a->ts_us, sent[nearest]->ts_us)) {
            nearest = i;
          }
        }
        first_copy_arrived = first_copy_arrived || nearest == 0;
      }
      if (!first_copy_arrived) ++dropped_then_delivered;
    }
  }
  EXPECT_GT(dropped_then_delivered, 0u)
      << "expected at least one frame dropped by netem and then retransmitted";
  EXPECT_EQ(extra_copies, planner.counters().frames_retransmitted)
      << "the log's repeated copies must match the planner's retransmission counter";
  // netem's 30% loss shows in the log (loose bounds: ~150 frames).
  const double loss = 1.0 - static_cast<double>(arrived_total) / static_cast<double>(copies_total);
  std::printf("candump: %zu frames logged; planner sequenced frames %zu, copies %zu, arrived %zu "
              "(loss %.0f%%), first copy lost then retransmitted: %zu, retransmissions %zu\n",
              records.size(), copies_sent.size(), copies_total, arrived_total, loss * 100,
              dropped_then_delivered, extra_copies);
  EXPECT_GT(loss, 0.10);
  EXPECT_LT(loss, 0.50);

  // --- heartbeats: the endpoint's own promise, on its own clock -------------------------
  // Gaps between kernel timestamps measure the VM's scheduling as much as the endpoint:
  // a starved loop sends late, and the latency between the endpoint reading its clock and
  // the kernel stamping the frame shortens or stretches a gap either way, so neither a
  // median nor a minimum gap is the endpoint's to keep. What it does keep, whatever the
  // scheduling: the timer is re-armed a full interval after every heartbeat, so besides
  // the immediate ones (first epoch heard, link up: two when there was no restart and no
  // link-down, checked above) it sends at most one per interval of its clock, the first at
  // once. The log shows no heartbeat the endpoint did not count, and heartbeats do come.
  const std::uint64_t span_us = monotonic_now_us() - loop_start_us;
  constexpr std::uint64_t kImmediateHeartbeats = 2;
  for (Direction dir : {Direction::Down, Direction::Up}) {
    const LinkEndpoint& sender = dir == Direction::Down ? planner : host;
    std::size_t logged = 0;
    for (const Seen& s : seen)
      // Count each heartbeat once: where it was sent (Down at rigvx0, Up at rigvx1).
      if (s.decoded.type == MsgType::Heartbeat && s.decoded.direction == dir &&
          s.at_planner_end == (dir == Direction::Down))
        ++logged;
    const char* who = dir == Direction::Down ? "planner" : "control host";
    const std::uint64_t sent = sender.counters().heartbeats_sent;
    std::printf("heartbeats from %s: %llu sent in %.1f s (at most %llu), %zu logged\n", who,
                static_cast<unsigned long long>(sent), span_us / 1e6,
                static_cast<unsigned long long>(kImmediateHeartbeats + 1 + span_us / kHeartbeat_us), logged);
    EXPECT_LE(sent, kImmediateHeartbeats + 1 + span_us / kHeartbeat_us) << who;
    EXPECT_LE(logged, sent) << who;
    EXPECT_GT(logged, 0u) << who;
  }
}

}  // namespace
}  // namespace rig::link
