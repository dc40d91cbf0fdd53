// candecode: a candump -L log (file or stdin) or a live interface -> one readable line per
// frame: "(timestamp) iface <describe_frame text>". A sequenced frame identical to one seen
// earlier on the same interface is marked "(repeat)": a retransmission or a duplicate.
// Malformed frames are printed as such (describe_frame says MALFORMED and why); an
// unreadable log line is reported as "source:line:col: message" on stderr and skipped,
// and the exit status is then 1. An Auth frame (PROTOCOL.md §11) is marked "[mac unchecked]",
// or, with --auth-key-file, "[mac ok]" / "[mac BAD]" after checking it against the frame
// before it with the freshness rebuilt from the log itself. With --json, each frame is one
// JSON object per line instead (the fields of tools/wireshark/rig.lua, by the same names).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "link/auth.hpp"
#include "link/candump_log.hpp"
#include "link/describe.hpp"
#include "link/messages.hpp"
#include "link/socketcan_transport.hpp"
#include "link/wire_layout.hpp"
#include "util/cli.hpp"
#include "util/stop_signal.hpp"

#include <nlohmann/json.hpp>

namespace {

using namespace rig::link;

const char* const kDescription =
    "usage: tools/candecode [--live IFACE [--count N] [--seconds S]] [FILE|-]\n"
    "  Decodes rig link frames into one line each. Reads a candump -L log from FILE, or\n"
    "  from stdin when FILE is '-' or absent; with --live, listens on IFACE (SocketCAN,\n"
    "  every id, error frames included) until interrupted, N frames or S seconds.\n"
    "  Repeated sequenced frames are marked '(repeat)'. Unreadable log lines go to stderr\n"
    "  as source:line:col and make the exit status 1. Auth frames (authenticated link) are\n"
    "  marked [mac unchecked], or with --auth-key-file [mac ok] / [mac BAD]: checked with the\n"
    "  key against the frame before them, the epochs and counters rebuilt from the log (so\n"
    "  the log must begin before the session does, as tools/demo's does).\n"
    "  --json writes one JSON object per frame and line instead: time, iface, id, data, the line,\n"
    "  sent, repeat, mac (ok, BAD, unchecked, or absent), and 'fields', the decoded fields\n"
    "  named as the Wireshark dissector's (tools/wireshark/rig.lua, without 'rig.').\n"
    "  --node N splits a fleet's log (one bus, several control hosts): only the frames of node N,\n"
    "  both directions (in Wireshark: the display filter rig.node == N).\n";
constexpr int kBadUsage = 2;

// Remembers the last kHistory sequenced frames per interface to mark repeats. Tool-side
// state, allocation allowed.
class RepeatTracker {
 public:
  bool seen_before(std::string_view iface, const CanFrame& f) {
    DecodedFrame d;
    if (decode_frame(f, d) != FrameError::None) return false;
    // Unsequenced frames are not tracked; neither is SegmentData (PROTOCOL.md §12): frames of
    // blocks 4 apart carry the same header, so equal payloads (a map's runs of zeros) would
    // look like repeats. Its sender counts the data frames it sends again.
    if (d.type == MsgType::Heartbeat || d.type == MsgType::Ack || d.type == MsgType::Auth ||
        d.type == MsgType::BlockAck || d.type == MsgType::SegmentData)
      return false;
    auto& h = history_[std::string(iface)];
    const Key k{f.id, f.len, f.data};
    for (const Key& old : h) {
      if (old == k) return true;
    }
    h.push_back(k);
    if (h.size() > kHistory) h.erase(h.begin());
    return false;
  }

 private:
  static constexpr std::size_t kHistory = 128;  // > 2 windows of 6-bit sequence numbers
  struct Key {
    std::uint32_t id;
    std::uint8_t len;
    decltype(CanFrame::data) data;
    bool operator==(const Key&) const = default;
  };
  std::map<std::string, std::vector<Key>> history_;
};

// Checks Auth frames as a receiver would (PROTOCOL.md §11.2), from the log alone: the
// epochs from the latest heartbeats of each direction, each 6-bit sequence number and
// next_expected unwrapped to the 64-bit value nearest the last one of its stream (all
// reset when an epoch changes). Tool-side state, allocation allowed.
class MacChecker {
 public:
  explicit MacChecker(std::optional<AuthKey> key) : key_(std::move(key)) {}
  // " [mac ...]" for an Auth frame, "" for anything else.
  std::string note(std::string_view iface, const CanFrame& f) {
    DecodedFrame d;
    if (decode_frame(f, d) != FrameError::None) return "";
    Session& s = sessions_[{std::string(iface), d.node}];
    Stream& st = s.dir[static_cast<int>(d.direction)];
    if (d.type != MsgType::Auth) {
      observe(s, d);
      st.waiting = f;
      st.waiting_decoded = d;
      st.counter = counter_of(s, st, d);
      return "";
    }
    if (!key_) return " [mac unchecked]";
    if (!st.waiting) return " [mac ? no frame before it]";
    const CanFrame w = *st.waiting;
    st.waiting.reset();
    std::uint16_t pe = s.planner_epoch, he = s.host_epoch;
    if (const auto* hb = std::get_if<HeartbeatMsg>(&st.waiting_decoded.body)) {
      const bool down = st.waiting_decoded.direction == Direction::Down;
      pe = down ? hb->epoch : hb->peer_epoch;
      he = down ? hb->peer_epoch : hb->epoch;
    }
    const auto& a = std::get<AuthMsg>(d.body);
    return mac_equal(frame_mac(*key_, w, pe, he, st.counter), a.mac) ? " [mac ok]" : " [mac BAD]";
  }

 private:
  struct Stream {
    std::optional<CanFrame> waiting;
    DecodedFrame waiting_decoded;
    std::uint64_t counter = 0;
    std::optional<std::uint64_t> last_seq, last_ack;
    std::uint64_t large_start_seq = 0;  // its latest Segment start frame (PROTOCOL.md §12.3)
    std::uint64_t data_block = 0;       // the block its SegmentData frames are in
  };
  struct Session {
    std::uint16_t planner_epoch = 0, host_epoch = 0;
    Stream dir[2];
  };
  static std::uint64_t unwrap(std::optional<std::uint64_t>& last, std::uint8_t six) {
    const std::uint64_t base = last.value_or(0);
    const std::int64_t step = (static_cast<std::int64_t>(six) - static_cast<std::int64_t>(base % kSeqModulus) + 96) % 64 - 32;
    const std::int64_t v = static_cast<std::int64_t>(base) + step;
    last = static_cast<std::uint64_t>(v < 0 ? v + kSeqModulus : v);
    return *last;
  }
  static std::uint64_t counter_of(Session& s, Stream& st, const DecodedFrame& d) {
    if (d.type == MsgType::Heartbeat) return 0;
    if (const auto* m = std::get_if<SegmentDataMsg>(&d.body)) {  // §12.3: 2^63 + 2^16 S + k
      if (m->block_mod4 == ((st.data_block + 1) & 3)) ++st.data_block;
      return (1ull << 63) + (st.large_start_seq << 16) + st.data_block * kBlockFrames + m->index;
    }
    if (const auto* a = std::get_if<BlockAckMsg>(&d.body)) {  // of the other direction's message
      const Stream& data = s.dir[d.direction == Direction::Down ? 1 : 0];
      return (1ull << 62) + (data.large_start_seq << 16) + a->block;
    }
    const std::uint64_t c = unwrap(d.type == MsgType::Ack ? st.last_ack : st.last_seq, d.header.seq);
    if (d.type == MsgType::Segment) {
      st.large_start_seq = c;
      st.data_block = 0;
    }
    return c;
  }
  static void observe(Session& s, const DecodedFrame& d) {
    const auto* hb = std::get_if<HeartbeatMsg>(&d.body);
    if (!hb) return;
    const bool down = d.direction == Direction::Down;
    const std::uint16_t pe = down ? hb->epoch : (hb->peer_epoch ? hb->peer_epoch : s.planner_epoch);
    const std::uint16_t he = down ? (hb->peer_epoch ? hb->peer_epoch : s.host_epoch) : hb->epoch;
    if (pe == s.planner_epoch && he == s.host_epoch) return;
    s.planner_epoch = pe;
    s.host_epoch = he;
    for (Stream& st : s.dir) {  // a new session: counters start again
      st.last_seq.reset();
      st.last_ack.reset();
    }
  }

  std::optional<AuthKey> key_;
  std::map<std::pair<std::string, std::uint8_t>, Session> sessions_;
};

using Json = nlohmann::ordered_json;

// The decoded fields of one frame for --json, named and valued as tools/wireshark/rig.lua's
// fields (PROTOCOL.md §7.1): the id's fields for every frame of the rig's range, the stored and
// the computed crc8, then either `error` or the message's fields. Empty for a frame outside
// the rig's range (the dissector does not claim it).
struct FieldsOf {
  Json& j;
  void operator()(const AckMsg& m) const {
    j["tag"] = m.tag;
    j["ack.next"] = m.next_expected;
    j["ack.sack"] = m.selective;
  }
  void operator()(const HeartbeatMsg& m) const {
    j["hb.epoch"] = m.epoch;
    j["hb.peer"] = m.peer_epoch;
    j["hb.status"] = node_status_name(m.status);
  }
  void operator()(const AuthMsg& m) const {
    const auto t = msg_type_from_code(m.for_code);
    j["auth.for"] = t ? msg_type_name(*t) : "?";
    j["auth.for_code"] = m.for_code;
    j["auth.low3"] = m.for_low3;
    j["auth.mac"] = hex(m.mac.data(), m.mac.size());
  }
  void operator()(const SegmentMsg& m) const {
    j["seg.end"] = m.end;
    j["seg.xfer"] = m.transfer_id;
    j["seg.kind"] = large_kind_name(m.kind);
    j["seg.len"] = m.total_len;
    j["seg.crc16"] = m.message_crc;
  }
  void operator()(const SegmentDataMsg& m) const {
    j["seg.blk"] = m.block_mod4;
    j["seg.req"] = m.request_ack;
    j["seg.index"] = m.index;
    j["seg.bytes"] = m.len;
    j["seg.payload"] = hex(m.bytes.data(), m.len);
  }
  void operator()(const BlockAckMsg& m) const {
    j["tag"] = m.tag;
    j["seg.xfer"] = m.transfer_id;
    j["ba.restart"] = m.restart;
    j["ba.block"] = m.block;
    j["ba.have"] = m.have;
    j["ba.bcrc"] = m.block_crc;
  }
  void operator()(const AppMessage& m) const { std::visit(*this, m); }
  void operator()(const ActionRequestMsg& m) const {
    j["req.want"] = m.want;
    j["req.free"] = m.free_slots;
  }
  void operator()(const ActionAssignMsg& m) const {
    j["aid"] = m.action_id;
    j["action"] = rig::route::action_name(m.action);
    j["heading"] = std::string(1, rig::route::dir_letter(m.state.dir));
    j["x"] = m.state.x;
    j["y"] = m.state.y;
  }
  void operator()(const ExecReportMsg& m) const {
    j["aid"] = m.action_id;
    j["reason"] = rig::route::fail_reason_name(m.reason);
    j["heading"] = std::string(1, rig::route::dir_letter(m.heading));
    j["dp_dx"] = m.dp_dx;
    j["dp_dy"] = m.dp_dy;
    j["far"] = m.far_decision_point();
    j["disp_cm"] = m.displacement_cm;
    j["untrusted"] = m.position_untrusted;
  }
  void operator()(const CancelMsg& m) const {
    j["first"] = m.first_action_id;
    j["count"] = m.count;
  }
  void operator()(const CancelConfirmMsg& m) const {
    j["first"] = m.first_action_id;
    j["count"] = m.count;
    j["cancelled"] = m.cancelled;
  }
  void operator()(const ResyncStateMsg& m) const {
    j["x"] = m.last_decision_point.x;
    j["y"] = m.last_decision_point.y;
    j["heading"] = std::string(1, rig::route::dir_letter(m.heading));
    j["disp_cm"] = m.displacement_cm;
    j["untrusted"] = m.position_untrusted;
  }
  static std::string hex(const std::uint8_t* p, std::size_t n) {
    std::string s;
    char b[4];
    for (std::size_t i = 0; i < n; ++i) {
      std::snprintf(b, sizeof b, "%02x", p[i]);
      s += b;
    }
    return s;
  }
};

Json frame_fields(const CanFrame& f) {
  Json j = Json::object();
  if (f.extended || f.remote || f.error || f.id > kStdIdMask || (f.id & kRigIdBit)) return j;
  const unsigned code = f.id >> wire::kIdCodeShift;
  j["code"] = code;
  j["prio"] = code >> 3;
  const auto type = msg_type_from_code(static_cast<std::uint8_t>(code));
  if (type) {
    j["type"] = msg_type_name(*type);
    j["dir"] = ((f.id >> wire::kIdDirectionShift) & wire::kIdDirectionMask) ? "up" : "down";
    j["node"] = f.id & wire::kIdNodeMask;
  }
  if (f.len >= 1 && type != MsgType::SegmentData) {  // SegmentData has no crc8 (PROTOCOL.md §12.1)
    j["crc"] = f.data[f.len - 1];
    j["crc_calc"] = frame_crc8(f);
  }
  DecodedFrame d;
  const FrameError e = decode_frame(f, d);
  if (e != FrameError::None) {
    j["error"] = frame_error_name(e);
    return j;
  }
  if (d.type != MsgType::Heartbeat && d.type != MsgType::Ack && d.type != MsgType::Auth &&
      d.type != MsgType::BlockAck && d.type != MsgType::SegmentData) {
    j["tag"] = d.header.tag;
    j["seq"] = d.header.seq;
  }
  std::visit(FieldsOf{j}, d.body);
  return j;
}

bool g_json = false;  // --json: one JSON object per frame instead of the text line
int g_node = 0;       // --node N: print only rig frames of node N (0: every frame)

// A rig frame (11-bit id in the rig's range, link/PROTOCOL.md §2) of control host node n.
bool of_node(const CanFrame& f, int n) {
  return !f.extended && !f.error && f.id <= 0x3FF && static_cast<int>(f.id & wire::kIdNodeMask) == n;
}

void print_line(const CandumpRecord& r, RepeatTracker& repeats, MacChecker& macs) {
  char ts[40];
  std::snprintf(ts, sizeof ts, "%010llu.%06llu",
                static_cast<unsigned long long>(r.timestamp_us / 1000000u),
                static_cast<unsigned long long>(r.timestamp_us % 1000000u));
  const std::string text = describe_frame(r.frame);
  const bool sent = r.direction == FrameDirection::Sent;
  const bool repeat = repeats.seen_before(r.interface, r.frame);
  const std::string mac = macs.note(r.interface, r.frame);
  if (g_node != 0 && !of_node(r.frame, g_node)) return;  // (seen above: repeats and MACs stay right)
  if (g_json) {
    const CanFrame& f = r.frame;
    char id[16];
    std::snprintf(id, sizeof id, f.extended ? "%08X" : "%03X", static_cast<unsigned>(f.id));
    Json j{{"time", ts},     {"iface", r.interface}, {"id", id},
           {"data", FieldsOf::hex(f.data.data(), f.len)}, {"line", text},
           {"sent", sent},   {"repeat", repeat}};
    // " [mac ok]" -> "ok"
    if (!mac.empty()) j["mac"] = mac.substr(std::strlen(" [mac "), mac.size() - std::strlen(" [mac ]"));
    j["fields"] = frame_fields(r.frame);
    std::puts(j.dump().c_str());
    return;
  }
  std::string line = "(" + std::string(ts) + ") " + std::string(r.interface) + " " + text;
  if (sent) line += " [sent]";
  if (repeat) line += " (repeat)";
  line += mac;
  std::puts(line.c_str());
}

int decode_log(std::istream& in, const std::string& source, MacChecker& macs) {
  CandumpReader reader(in, source);
  RepeatTracker repeats;
  CandumpRecord r;
  int bad_lines = 0;
  for (;;) {
    if (reader.next(r)) {
      print_line(r, repeats, macs);
      continue;
    }
    if (reader.error().empty()) break;
    std::fflush(stdout);
    std::fprintf(stderr, "candecode: %s\n", reader.error().c_str());
    ++bad_lines;
  }
  if (bad_lines > 0) {
    std::fprintf(stderr, "candecode: %d unreadable line%s in %s\n", bad_lines,
                 bad_lines == 1 ? "" : "s", source.c_str());
    return 1;
  }
  return 0;
}

int decode_live(const std::string& iface, long count, double seconds, MacChecker& macs) {
  {
    SocketCanTransport can(iface);
    if (!can.is_open()) {
      std::fprintf(stderr, "candecode: %s\n", can.open_error().c_str());
      return 1;
    }
    rig::util::catch_stop_signals();
    RepeatTracker repeats;
    const std::uint64_t end_us =
        seconds > 0 ? realtime_now_us() + static_cast<std::uint64_t>(seconds * 1e6) : 0;
    long n = 0;
    CanFrame f;
    while (!rig::util::stop_requested() && (count <= 0 || n < count)) {
      if (end_us != 0 && realtime_now_us() >= end_us) break;
      if (!can.receive(f)) {
        can.wait_readable(100);
        continue;
      }
      CandumpRecord r;
      r.timestamp_us = f.timestamp_us;
      r.interface = iface;
      r.frame = f;
      print_line(r, repeats, macs);
      std::fflush(stdout);
      ++n;
    }
    if (can.counters().dropped_by_kernel > 0) {
      std::fprintf(stderr, "candecode: the kernel dropped %llu frames (receive buffer full)\n",
                   static_cast<unsigned long long>(can.counters().dropped_by_kernel));
    }
    return 0;
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string live, file, key_path;
  long count = 0;
  double seconds = 0;
  CLI::App app{"", "candecode"};
  rig::cli::configure(app, kDescription, "");
  auto* live_option = app.add_option("--live", live, "listen on this SocketCAN interface")->type_name("IFACE");
  rig::cli::add_converted(app, "--count", count,
                          rig::cli::number_form<long>("N", "a non-negative number", [](long n) { return n >= 0; }),
                          "with --live: stop after N frames (default 0: no limit)");
  rig::cli::add_converted(app, "--seconds", seconds,
                          rig::cli::number_form<double>("S", "a non-negative number", [](double s) { return s >= 0; }),
                          "with --live: stop after S seconds (default 0: no limit)");
  app.add_option("--auth-key-file", key_path, "check Auth frames with this key file (as the hosts take it)")
      ->type_name("FILE");
  app.add_flag("--json", g_json, "one JSON object per frame (the dissector's field names) instead of text");
  rig::cli::add_converted(app, "--node", g_node,
                          rig::cli::number_form<int>("N", "a node id 1..15", [](int n) { return n >= 1 && n <= 15; }),
                          "only the frames of control host node N (a fleet's robot: tools/demo --robots gives the "
                          "k-th robot node k), both directions");
  app.add_option("file", file, "a candump -L log; '-' or absent: stdin")->type_name("FILE|-")->excludes(live_option);
  if (const auto status = rig::cli::parse(app, argc, argv, kBadUsage)) return *status;
  std::optional<AuthKey> key;
  if (!key_path.empty()) {
    key.emplace();
    if (auto err = load_auth_key(key_path, *key)) {
      std::fprintf(stderr, "candecode: --auth-key-file %s\n", err->c_str());
      return kBadUsage;
    }
  }
  MacChecker macs(key);
  if (!live.empty()) return decode_live(live, count, seconds, macs);
  if (file.empty() || file == "-") return decode_log(std::cin, "<stdin>", macs);
  std::ifstream in(file);
  if (!in) {
    std::fprintf(stderr, "candecode: cannot read %s: %s\n", file.c_str(), std::strerror(errno));
    return 1;
  }
  return decode_log(in, file, macs);
}
