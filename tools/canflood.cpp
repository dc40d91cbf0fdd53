// canflood: a hostile node on the rig's bus. Floods an interface at a set frame rate with
// frames the link must count and drop — never deliver, never crash on — while a run goes
// on, and learns from the live traffic to imitate it:
//   noise       random ids outside the rig range (11-bit with bit 10 set, and 29-bit),
//               random length and data: the kernel filter of each host drops them
//   bad-crc     rig ids of the node, both directions, every message type, random data and
//               length, the crc8 wrong on purpose
//   bad-length  a live frame re-sent one to three bytes shorter or longer (crc8 made anew
//               over what is sent)
//   bad-field   a live ActionAssign/ExecReport with a field the protocol has not got
//               (action 5..7; dp -128 in one coordinate only), crc8 made anew
//   stale-tag   a live sequenced frame or ack with another session tag, crc8 made anew
//   replay      a live sequenced frame or ack re-sent unchanged a few milliseconds later
// No frame it sends can be valid: each is malformed, of another session, or a duplicate the
// receiver has already taken. (A valid-looking forgery is a different threat: the link's
// authentication, not its CRC, has to stop that.)
// Prints what it sent by kind; --stats FILE writes the same as JSON.
#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <random>
#include <string>
#include <variant>
#include <vector>

#include "link/can_id.hpp"
#include "link/messages.hpp"
#include "link/socketcan_transport.hpp"
#include "util/cli.hpp"
#include "util/exit_status.hpp"
#include "util/json_text.hpp"
#include "util/stop_signal.hpp"

namespace {

using namespace rig::link;

enum Kind { kNoise, kBadCrc, kBadLength, kBadField, kStaleTag, kReplay, kKindCount };
constexpr const char* kKindNames[kKindCount] = {"noise", "bad-crc", "bad-length", "bad-field",
                                                "stale-tag", "replay"};

const char* const kDescription =
    "usage: canflood --iface IFACE [--rate FPS] [--seconds S] [--node N] [--seed N]\n"
    "                [--kinds LIST] [--stats FILE]\n"
    "  A hostile node: floods IFACE with frames the rig must drop (see the kinds below),\n"
    "  imitating the live traffic it hears, until S seconds pass or SIGTERM/SIGINT.\n";
const std::string kFooter = rig::exit_status_footer(
    {{rig::ExitStatus::Ok, "done"}, {rig::ExitStatus::BadInput, "bad usage or the interface cannot be opened"}});
constexpr int kBadUsage = rig::code(rig::ExitStatus::BadInput);

bool is_sequenced(MsgType t) { return t != MsgType::Heartbeat; }

// The live frames heard so far (rig range only), a small ring: templates to imitate.
struct Heard {
  static constexpr std::size_t kSize = 64;
  CanFrame frames[kSize];
  std::uint64_t heard_at_us[kSize] = {};
  std::size_t count = 0;
  void add(const CanFrame& f, std::uint64_t now_us) {
    frames[count % kSize] = f;
    heard_at_us[count % kSize] = now_us;
    ++count;
  }
  std::size_t size() const { return count < kSize ? count : kSize; }
};

std::uint64_t now_us() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000u + static_cast<std::uint64_t>(ts.tv_nsec) / 1000u;
}

void reseal(CanFrame& f) {
  if (f.len > 0) f.data[f.len - 1] = frame_crc8(f);
}

class Flood {
 public:
  Flood(std::uint8_t node, std::uint64_t seed) : node_(node), rng_(seed) {}

  // One frame of `kind`, or false when it needs a live template not heard lately.
  // current_tag: the session tag of the live traffic (from its heartbeats), -1 unknown.
  bool make(Kind kind, const Heard& heard, std::uint64_t t_us, int current_tag, CanFrame& f) {
    f = CanFrame{};
    switch (kind) {
      case kNoise: return make_noise(f);
      case kBadCrc: return make_bad_crc(f);
      case kBadLength: return template_of(heard, t_us, Need::Any, f) && bad_length(f);
      case kBadField:
        // A live ActionAssign or ExecReport is rare on a flooded bus, and the listening
        // hears a small share of it (the kernel drops most frames under the flood): when
        // none is young, a fresh one with the live tag stands in for it.
        return (template_of(heard, t_us, Need::FieldBearing, f) || fresh_field_bearing(current_tag, f)) && bad_field(f);
      case kStaleTag:
        return current_tag >= 0 && template_of(heard, t_us, Need::Sequenced, f) && stale_tag(f, current_tag);
      case kReplay: return template_of(heard, t_us, Need::Any, f);
      default: return false;
    }
  }

 private:
  std::uint32_t pick(std::uint32_t n) { return std::uniform_int_distribution<std::uint32_t>(0, n - 1)(rng_); }

  bool make_noise(CanFrame& f) {
    f.extended = pick(4) == 0;
    f.id = f.extended ? pick(1u << 29) : (kRigIdBit | pick(0x400));
    fill_random(f, static_cast<std::uint8_t>(pick(9)));
    return true;
  }
  bool make_bad_crc(CanFrame& f) {
    static constexpr MsgType kTypes[] = {MsgType::Ack, MsgType::Cancel, MsgType::CancelConfirm,
                                         MsgType::ActionAssign, MsgType::ActionRequest,
                                         MsgType::ExecReport, MsgType::ResyncState,
                                         MsgType::Heartbeat, MsgType::Segment, MsgType::BlockAck};
    f.id = make_can_id(kTypes[pick(std::size(kTypes))], pick(2) ? Direction::Up : Direction::Down, node_);
    fill_random(f, static_cast<std::uint8_t>(1 + pick(8)));
    f.data[f.len - 1] = static_cast<std::uint8_t>(frame_crc8(f) ^ (1 + pick(255)));
    return true;
  }
  // A genuine frame of our node heard within the last kTemplateAge_us: any (heartbeats
  // included), a sequenced one (with a session tag), or an ActionAssign/ExecReport. Young
  // templates only: a replay must reach the receiver while its sequence number is still
  // inside the window behind the receiver, where it is recognised as a duplicate.
  static constexpr std::uint64_t kTemplateAge_us = 100'000;
  enum class Need { Any, Sequenced, FieldBearing };
  bool template_of(const Heard& heard, std::uint64_t t_us, Need need, CanFrame& f) {
    for (int tries = 0; tries < 8 && heard.size() > 0; ++tries) {
      const std::size_t k = pick(static_cast<std::uint32_t>(heard.size()));
      if (t_us - heard.heard_at_us[k] > kTemplateAge_us) continue;
      const CanFrame& t = heard.frames[k];
      const auto fields = decode_can_id(t.id);
      if (!fields || fields->node != node_) continue;
      if (need != Need::Any && !is_sequenced(fields->type)) continue;
      if (need == Need::FieldBearing && fields->type != MsgType::ActionAssign &&
          fields->type != MsgType::ExecReport)
        continue;
      f = t;
      return true;
    }
    return false;
  }
  // A field-bearing frame of our node with the live session tag (unknown yet: false), a
  // random sequence number and action id, encoded by the rig's own codec: an ActionAssign
  // down or an ExecReport up, so that both hosts receive some.
  bool fresh_field_bearing(int current_tag, CanFrame& f) {
    if (current_tag < 0) return false;
    const SeqHeader h{static_cast<std::uint8_t>(current_tag), static_cast<std::uint8_t>(pick(kSeqModulus))};
    const auto id = static_cast<ActionId>(pick(kActionIdModulus));
    const auto heading = static_cast<rig::route::Dir>(pick(4));
    if (pick(2) == 0) {
      ActionAssignMsg m;
      m.action_id = id;
      m.action = rig::route::Action::GoAhead;
      m.state = {static_cast<int>(pick(16)), static_cast<int>(pick(16)), heading};
      return encode_app(m, Direction::Down, node_, h, f) == EncodeError::None;
    }
    ExecReportMsg m;
    m.action_id = id;
    m.heading = heading;
    return encode_app(m, Direction::Up, node_, h, f) == EncodeError::None;
  }
  bool bad_length(CanFrame& f) {
    const int delta = static_cast<int>(1 + pick(3)) * (pick(2) ? 1 : -1);
    const int len = static_cast<int>(f.len) + delta;
    if (len < 1 || len > 8) return false;
    for (int i = f.len; i < len; ++i) f.data[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(pick(256));
    f.len = static_cast<std::uint8_t>(len);
    reseal(f);
    return true;
  }
  bool bad_field(CanFrame& f) {
    // Values PROTOCOL.md §3.3 calls bad-field: in an ActionAssign, action 5..7 (w's bits
    // 11-13 = data[2] bits 3-5); in an ExecReport, dp −128 in one coordinate only.
    if (decode_can_id(f.id)->type == MsgType::ActionAssign) {
      const auto action = static_cast<std::uint8_t>(5 + pick(3));
      f.data[2] = static_cast<std::uint8_t>((f.data[2] & ~0x38) | (action << 3));
    } else {
      f.data[3] = 0x80;  // dp_dx = -128
      f.data[4] = static_cast<std::uint8_t>(pick(128));  // dp_dy != -128
    }
    reseal(f);
    return true;
  }
  bool stale_tag(CanFrame& f, int current_tag) {
    const std::uint8_t other = static_cast<std::uint8_t>((current_tag + 1 + static_cast<int>(pick(3))) & 3);
    f.data[0] = static_cast<std::uint8_t>((other << 6) | (f.data[0] & 0x3F));
    reseal(f);
    return true;
  }
  void fill_random(CanFrame& f, std::uint8_t len) {
    f.len = len;
    for (std::size_t i = 0; i < len; ++i) f.data[i] = static_cast<std::uint8_t>(pick(256));
  }
  std::uint8_t node_;
  std::mt19937_64 rng_;
};

// LIST: comma-separated kind names; each enables its kind, the others stay off.
rig::cli::ValueForm<std::array<bool, kKindCount>> kinds_form() {
  return {"LIST", "", [](const std::string& v) {
            std::array<bool, kKindCount> enabled{};
            for (std::size_t from = 0; from <= v.size();) {
              const std::size_t comma = std::min(v.find(',', from), v.size());
              const std::string k = v.substr(from, comma - from);
              const auto* name = std::find(std::begin(kKindNames), std::end(kKindNames), k);
              if (name == std::end(kKindNames)) throw CLI::ValidationError("--kinds: unknown kind '" + k + "'");
              enabled[static_cast<std::size_t>(name - std::begin(kKindNames))] = true;
              from = comma + 1;
            }
            return std::optional(enabled);
          }};
}

}  // namespace

int main(int argc, char** argv) {
  std::string iface, stats_path;
  double rate_fps = 8000.0, seconds = 0.0;
  int node = 1;
  std::uint64_t seed = 1;
  std::array<bool, kKindCount> enabled;
  enabled.fill(true);
  CLI::App app{"", "canflood"};
  rig::cli::configure(app, kDescription, kFooter);
  app.add_option("--iface", iface, "the SocketCAN interface to flood")->type_name("IFACE")->required();
  rig::cli::add_converted(app, "--rate", rate_fps,
                          rig::cli::number_form<double>("FPS", "frames per second in (0, 1000000]",
                                                        [](double r) { return r > 0 && r <= 1e6; }),
                          "frames per second (default 8000: a 1 Mbit/s bus at its limit)");
  rig::cli::add_converted(app, "--seconds", seconds,
                          rig::cli::number_form<double>("S", "seconds >= 0", [](double t) { return t >= 0; }),
                          "stop after S seconds (default: run until signalled)");
  rig::cli::add_converted(app, "--node", node, rig::cli::range_form<int>("N", 1, kMaxNodeId),
                          "the control host node to imitate (default 1)");
  rig::cli::add_converted(app, "--seed", seed, rig::cli::number_form<std::uint64_t>("N", "an unsigned integer"),
                          "seed of the flood's choices (default 1)");
  rig::cli::add_converted(app, "--kinds", enabled, kinds_form(),
                          "comma-separated, default all: noise, bad-crc, bad-length,\n"
                          "bad-field, stale-tag, replay");
  app.add_option("--stats", stats_path, "write frames sent per kind as JSON on exit")->type_name("FILE");
  if (const auto status = rig::cli::parse(app, argc, argv, kBadUsage)) return *status;
  std::vector<int> kinds;
  for (int j = 0; j < kKindCount; ++j) if (enabled[j]) kinds.push_back(j);

  // One socket to hear and to send: it never hears its own frames (CAN_RAW_RECV_OWN_MSGS
  // off), so the live traffic it learns from is not drowned by its own flood; the kernel
  // filter keeps the other ids out of its receive queue (a filter does not limit sending).
  SocketCanOptions opts{.interface = iface, .filters = {}, .receive_error_frames = false};
  opts.filters.push_back(to_id_filter(kRigRxFilter));
  opts.receive_buffer_bytes = 1 << 20;
  SocketCanTransport can(opts);
  if (!can.is_open()) {
    std::fprintf(stderr, "canflood: %s\n", can.open_error().c_str());
    return kBadUsage;
  }
  rig::util::catch_stop_signals();

  Heard heard;
  Flood flood(static_cast<std::uint8_t>(node), seed);
  std::uint64_t sent[kKindCount] = {}, would_block = 0, failed = 0;
  const std::uint64_t t0 = now_us();
  const double period_us = 1e6 / rate_fps;
  std::uint64_t n = 0;
  std::mt19937_64 choose(seed ^ 0x5EED);
  int current_tag = -1;
  // What the listening heard, for the stats: genuine heartbeats, genuine sequenced frames
  // of the live session, and decodable rig frames of another tag (ours come back from the
  // far end's flooder, and the previous session's).
  std::uint64_t heard_heartbeats = 0, heard_sequenced = 0, heard_off_tag = 0, heard_undecodable = 0;
  while (!rig::util::stop_requested()) {
    const std::uint64_t t = now_us();
    if (seconds > 0.0 && static_cast<double>(t - t0) >= seconds * 1e6) break;
    // Hear the genuine traffic: frames that decode and carry the live session's tag (our
    // own stale or malformed frames come back on this socket too and must not be taken
    // for templates). The tag is (planner epoch + host epoch) mod 4, from heartbeats.
    CanFrame live;
    while (can.receive(live)) {
      DecodedFrame d;
      if (decode_frame(live, d) != FrameError::None || d.node != node) {
        ++heard_undecodable;
        continue;
      }
      if (d.type == MsgType::Heartbeat) {
        const auto& hb = std::get<HeartbeatMsg>(d.body);
        if (hb.peer_epoch != 0) current_tag = (hb.epoch + hb.peer_epoch) & 3;
        ++heard_heartbeats;
      } else if (current_tag < 0 || d.header.tag != current_tag) {
        ++heard_off_tag;
        continue;
      } else {
        ++heard_sequenced;
      }
      // Keep each frame once (the other end's flooder replays it too); a frame heard again
      // (a heartbeat repeats the same bytes) is young again.
      bool copy = false;
      for (std::size_t k = 0; k < heard.size() && !copy; ++k)
        if (heard.frames[k].id == live.id && heard.frames[k].len == live.len &&
            heard.frames[k].data == live.data) {
          copy = true;
          heard.heard_at_us[k] = t;
        }
      if (!copy) heard.add(live, t);
    }
    // Send what is due by now (a burst after a late wake-up keeps the mean rate).
    const auto due = static_cast<std::uint64_t>(static_cast<double>(t - t0) / period_us);
    for (; n < due && !rig::util::stop_requested(); ++n) {
      const int kind = kinds[choose() % kinds.size()];
      CanFrame f;
      if (!flood.make(static_cast<Kind>(kind), heard, t, current_tag, f) &&
          !flood.make(kNoise, heard, t, current_tag, f))
        continue;
      const SendResult r = can.send(f);
      if (r == SendResult::Sent) ++sent[f.extended || (f.id & kRigIdBit) ? kNoise : kind];
      else if (r == SendResult::WouldBlock) ++would_block;
      else ++failed;
    }
    const timespec nap{0, 200'000};  // 0.2 ms: the pacing grain
    nanosleep(&nap, nullptr);
  }
  // The statistics (tools/demo's flood-SIDE.json, read by tests/e2e/check_run.py): frames
  // sent per kind, then the totals and what was heard.
  rig::json::Json stats;
  std::uint64_t total = 0;
  for (int j = 0; j < kKindCount; ++j) {
    stats[kKindNames[j]] = sent[j];
    total += sent[j];
  }
  const double elapsed_s = static_cast<double>(now_us() - t0) * 1e-6;
  stats["total"] = total;
  stats["would_block"] = would_block;
  stats["failed"] = failed;
  stats["seconds"] = rig::json::decimals6(elapsed_s);
  stats["heard"] = heard.count;
  stats["heard_heartbeats"] = heard_heartbeats;
  stats["heard_sequenced"] = heard_sequenced;
  stats["heard_off_tag"] = heard_off_tag;
  stats["heard_undecodable"] = heard_undecodable;
  stats["dropped_by_kernel"] = can.counters().dropped_by_kernel;
  stats["current_tag"] = current_tag;
  const std::string json = rig::json::text(stats);
  std::printf("canflood: %s: %s\n", iface.c_str(), json.c_str());
  if (!stats_path.empty()) {
    if (std::FILE* f = std::fopen(stats_path.c_str(), "w")) {
      std::fprintf(f, "%s\n", json.c_str());
      std::fclose(f);
    }
  }
  return rig::code(rig::ExitStatus::Ok);
}
