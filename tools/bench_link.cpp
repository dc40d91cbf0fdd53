// bench_link: the link protocol over real SocketCAN beside kernel baselines measured in the
// same run, on one interface (default vcan0):
//   round trip  ActionAssign -> ExecReport through two LinkEndpoints (each on its own thread
//               and socket)   vs   a bare CAN_RAW 8-byte ping-pong (same thread layout);
//   authenticated  both link phases again with a key (PROTOCOL.md §11: every frame followed
//               by its MAC frame), so the cost of authentication stands beside the plain link;
//   goodput     one 4 KiB large message through the link's segmentation (until delivered)
//               vs   kernel ISO-TP (can-isotp) with its default 50 us frame gap and with
//               the gap off.
// A monitor socket counts every frame on the bus per phase, so the report also gives frames
// and bus time per operation at 500 kbit/s and 1 Mbit/s (can-utils frame lengths) — figures
// that do not depend on how fast this machine (or the VM) runs.
// Writes the report to OUT.txt and OUT.json (default out/bench-link).
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "link/candump_log.hpp"
#include "link/describe.hpp"
#include "link/endpoint_loop.hpp"
#include "link/session.hpp"
#include "link/socketcan_transport.hpp"
#include "tools/bench_support.hpp"
#include "tools/link_print.hpp"
#include "util/cli.hpp"
#include "util/json_text.hpp"

namespace {

using namespace rig::link;
using rig::bench::BusMonitor;
using rig::bench::Summary;
using rig::bench::summarize;

const char* const kDescription =
    "usage: tools/bench-link [--bus controllers] [--iface IF] [--peer-iface IF] [--rtt N] [--goodput N]\n"
    "                        [--size BYTES] [--out PREFIX]\n"
    "  Benchmarks the rig link over SocketCAN with baselines from the same run:\n"
    "  request->response round trip (median, p99) beside a bare CAN_RAW ping-pong, and the\n"
    "  goodput of one BYTES message (default 4096) through the link's segmentation beside\n"
    "  kernel ISO-TP (can-isotp); both link phases also with authentication (a key), beside\n"
    "  the plain link. Prints a report and writes PREFIX.txt and PREFIX.json\n"
    "  (default out/bench-link). Runs inside tools/canvm when this kernel has no vcan.\n"
    "  --bus controllers (the tools/bench-link script): the same figures on two SJA1000\n"
    "  controllers (can0 <-> can1, tools/canvm --controllers 2) beside vcan0, in one run;\n"
    "  writes PREFIX-vcan.*, PREFIX-controllers.* and PREFIX-compare.txt.\n";
constexpr int kBadUsage = 2;
constexpr std::size_t kFirstTransfer = 3;  // phases before it are round trips
constexpr int kWarmupRounds = 50;  // round trips run before the measured ones (run_link)
constexpr int kRawBlock = 100;     // bare ping-pongs per block interleaved with the link's
constexpr std::uint32_t kRawPing = 0x7A0, kRawPong = 0x7A1;  // the bare ping-pong's ids

struct Phase {
  std::string name;
  Summary s;        // [us] for round trips, [s] for transfers
  double frames_per_op = 0;
  double payload_per_op = 0;    // data bytes per op on the bus
  double bits_worst_per_op = 0;
  double bits_nominal_per_op = 0;
  // Every frame's bits at the nominal and at the data rate over the phase ([0] no stuffing, [1]
  // worst case): the bus time of a CAN FD phase (classic frames all at the nominal rate).
  BusMonitor::RateBits rate_bits[2];
  double op_count = 1;  // operations rate_bits is over
  std::uint64_t dropped = 0;    // monitor socket drops (frames not counted)
  std::string failure;          // why the phase could not finish ("" when it did)
  std::string note;             // printed under the phase's row
};

Phase measured(std::string name, std::vector<double> samples, BusMonitor& mon) {
  mon.drain();
  Phase p;
  p.name = std::move(name);
  p.s = summarize(std::move(samples));
  const double n = p.s.n > 0 ? static_cast<double>(p.s.n) : 1.0;
  p.frames_per_op = static_cast<double>(mon.frames()) / n;
  p.payload_per_op = static_cast<double>(mon.payload_bytes()) / n;
  p.bits_worst_per_op = static_cast<double>(mon.bits_worst()) / n;
  p.bits_nominal_per_op = static_cast<double>(mon.bits_nominal()) / n;
  p.rate_bits[0] = mon.rate_bits(false);
  p.rate_bits[1] = mon.rate_bits(true);
  p.op_count = n;
  p.dropped = mon.dropped();
  return p;
}

// The control-host side of the benchmark: its own thread, socket and loop. It answers each
// ActionAssign with an ExecReport at once and timestamps large-message delivery.
class HostSide final : public LinkListener {
 public:
  explicit HostSide(LinkEndpoint*& self) : self_(self) {}
  void on_message(const AppMessage& m) override {
    if (const auto* a = std::get_if<ActionAssignMsg>(&m)) {
      ExecReportMsg r{.action_id = a->action_id, .heading = a->state.dir};
      if (self_->send(r, monotonic_now_us()) != SendStatus::Accepted) ++refused;
    }
  }
  void on_large_message(LargeKind, std::span<const std::uint8_t> bytes) override {
    last_large_len = bytes.size();
    large_delivered_us.store(monotonic_now_us());
    large_count.fetch_add(1);
  }
  void on_link_event(const LinkEvent&) override {}
  std::atomic<std::uint64_t> large_delivered_us{0};
  std::atomic<int> large_count{0};
  std::size_t last_large_len = 0;
  int refused = 0;

 private:
  LinkEndpoint*& self_;
};

class PlannerSide final : public LinkListener {
 public:
  void on_message(const AppMessage& m) override {
    if (const auto* r = std::get_if<ExecReportMsg>(&m)) last_report = r->action_id;
  }
  void on_large_message(LargeKind, std::span<const std::uint8_t>) override {}
  void on_link_event(const LinkEvent& e) override {
    if (e.kind == LinkEvent::Kind::LinkDown) ++link_downs;
  }
  int last_report = -1;
  int link_downs = 0;
};

struct LinkResults {
  std::vector<double> rtt_us;
  // interleave_raw: bare ping-pongs run in blocks between the link's round trips (the same
  // count), so that a change in the VM's scheduling weighs on both alike.
  std::vector<double> raw_interleaved_us;
  std::vector<double> transfer_s;
  std::uint64_t retransmitted = 0;
  std::uint64_t window_full = 0;
  double planner_rto_mean_us = 0;  // the planner's RTO after each round trip, averaged
  std::uint32_t planner_rto_max_us = 0;
  std::string planner_counters, host_counters;
  std::string error;
};

// Runs both link phases; mon is drained/reset between them by the caller's lambdas.
LinkResults run_link(const std::string& iface, const std::string& peer_iface, int rtt_rounds, int transfers,
                     std::size_t size, BusMonitor& mon, Phase& rtt_phase, const std::optional<AuthKey>& key,
                     const std::string& label,
                     LinkConfig::RtoMode rto_mode = LinkConfig::RtoMode::Adaptive, bool fd = false,
                     bool interleave_raw = false) {
  LinkResults out;
  const std::uint8_t node = 3;
  SocketCanTransport planner_can(SocketCanOptions{
      .interface = iface, .filters = {to_id_filter(kPlannerRxFilter)},
      .receive_buffer_bytes = 1 << 20, .fd = fd});
  SocketCanTransport host_can(SocketCanOptions{
      .interface = peer_iface, .filters = {to_id_filter(control_host_rx_filter(node))},
      .receive_buffer_bytes = 1 << 20, .fd = fd});
  for (const auto* can : {&planner_can, &host_can})
    if (!can->is_open()) throw std::runtime_error(can->open_error());
  PlannerSide planner_side;
  LinkEndpoint* host_ptr = nullptr;
  HostSide host_side(host_ptr);
  // Two runs in one process: epochs apart from the clock's, so the second session is new.
  const std::uint16_t epoch = static_cast<std::uint16_t>((epoch_from_clock(realtime_now_us()) + (key ? 2 : 0)) % 65535 + 1);
  LinkConfig pc{.role = Role::Planner, .control_host_node = node, .local_epoch = epoch};
  pc.auth = key;
  pc.rto_mode = rto_mode;
  pc.fd = fd;
  LinkConfig hc = pc;
  hc.role = Role::ControlHost;
  hc.local_epoch = static_cast<std::uint16_t>(epoch % 65535 + 1);
  LinkEndpoint planner(planner_can, planner_side, pc);
  LinkEndpoint host(host_can, host_side, hc);
  host_ptr = &host;

  std::atomic<bool> stop{false};
  std::thread host_thread([&] {
    rig::bench::pin_this_thread(rig::bench::kAnswererCpu);
    EndpointLoop loop;
    loop.add(host, host_can);
    while (!stop.load()) loop.step(20'000);
  });
  EndpointLoop loop;
  loop.add(planner, planner_can);
  if (!loop.run_until([&] { return planner.is_up(); }, 20'000'000)) {
    out.error = "link did not come up within 20 s";
  }
  loop.run_for(200'000);
  mon.reset();
  // The first kWarmupRounds round trips are not measured (nor their frames counted): under
  // QEMU TCG the first runs of a code path include its translation, and the link's path is
  // longer than the bare ping-pong's (with 100 round trips the medians read 1.5-3.1x).
  if (interleave_raw) mon.ignore_ids(kRawPing, kRawPong);
  const auto raw_block = [&] {
    // The planner's endpoint is not stepped during the block: first let its delayed Ack
    // (ack_delay) go out, or the control host would repeat its last report meanwhile.
    loop.run_for(2 * LinkConfig{}.ack_delay_us + 2'000);
    const auto r = rig::bench::raw_ping_pong_us(iface, peer_iface, kRawBlock, kRawPing, kRawPong);
    out.raw_interleaved_us.insert(out.raw_interleaved_us.end(), r.begin(), r.end());
  };
  for (int i = -kWarmupRounds; out.error.empty() && i < rtt_rounds; ++i) {
    if (i == 0) mon.reset();
    if (interleave_raw && i >= 0 && i % kRawBlock == 0) raw_block();
    const ActionId aid = static_cast<ActionId>((i + kWarmupRounds) % kActionIdModulus);
    const double t0 = rig::bench::now_s();
    const ActionAssignMsg m{.action_id = aid, .action = rig::route::Action::GoAhead,
                            .state = {1, 1, rig::route::Dir::E}};
    // A full window is back-pressure, not an error: wait for acks (counted in the report).
    bool accepted = false;
    loop.run_until([&] { return accepted = planner.send(m, monotonic_now_us()) == SendStatus::Accepted; },
                   10'000'000);
    if (!accepted) {
      out.error = "send refused for 10 s during round trip " + std::to_string(i) + "; planner " +
                  std::string(link_state_name(planner.state())) + ", " +
                  std::to_string(planner.tx_free_slots()) + " free slots\n" +
                  describe_counters(planner.counters());
      break;
    }
    if (!loop.run_until([&] { return planner_side.last_report == aid; }, 10'000'000)) {
      out.error = "no report for round trip " + std::to_string(i);
      break;
    }
    if (i < 0) continue;
    out.rtt_us.push_back((rig::bench::now_s() - t0) * 1e6);
    out.planner_rto_mean_us += planner.current_rto_us() / static_cast<double>(rtt_rounds);
    out.planner_rto_max_us = std::max(out.planner_rto_max_us, planner.current_rto_us());
  }
  // Let the last acks cross before counting; heartbeats during the phase are counted too.
  loop.run_for(100'000);
  rtt_phase = measured(label + " ActionAssign->ExecReport", out.rtt_us, mon);
  mon.ignore_ids(1, 0);

  std::vector<std::uint8_t> payload(size);
  for (std::size_t i = 0; i < size; ++i) payload[i] = static_cast<std::uint8_t>(i * 13 + 5);
  mon.reset();
  for (int r = 0; out.error.empty() && r < transfers; ++r) {
    payload[0] = static_cast<std::uint8_t>(r);
    const int before = host_side.large_count.load();
    const std::uint64_t t0 = monotonic_now_us();
    if (planner.send_large(LargeKind::MapUpdate, payload, t0) != SendStatus::Accepted) {
      out.error = "send_large refused in transfer " + std::to_string(r);
      break;
    }
    if (!loop.run_until([&] { return host_side.large_count.load() > before; }, 60'000'000)) {
      out.error = "large message " + std::to_string(r) + " not delivered within 60 s";
      break;
    }
    out.transfer_s.push_back(static_cast<double>(host_side.large_delivered_us.load() - t0) / 1e6);
    // The next transfer starts once this one is fully acknowledged.
    loop.run_until([&] { return !planner.large_in_progress(); }, 10'000'000);
  }
  out.retransmitted = planner.counters().frames_retransmitted + host.counters().frames_retransmitted +
                     planner.counters().data_frames_sent -
                     planner.counters().large_accepted * data_frame_count(size, fd ? kFdDataPayload : kDataPayload);
  out.window_full = planner.counters().window_full;
  out.planner_counters = describe_counters(planner.counters());
  out.host_counters = describe_counters(host.counters());
  stop = true;
  host_thread.join();
  if (out.error.empty() && host_side.last_large_len != size) out.error = "large message size wrong";
  return out;
}

// Loss needs a link that really drops: on vcan the kernel loops every frame back to the
// local sockets before the qdisc, so netem there loses nothing. A vxcan pair (as
// tools/canbus makes for the demo) forwards in its transmit path, so netem on each end drops
// that end's frames for the other: loss in both directions.
constexpr const char* kLossA = "rigbenchA";
constexpr const char* kLossB = "rigbenchB";
void sh(const std::string& cmd) {
  if (std::system(cmd.c_str()) != 0) throw std::runtime_error("failed: " + cmd);
}
void set_loss(int pct) {
  for (const char* dev : {kLossA, kLossB})
    sh(std::string("tc qdisc replace dev ") + dev + " root netem loss " + std::to_string(pct) + "%");
}
void remove_loss_pair() { (void)std::system((std::string("ip link del ") + kLossA + " 2>/dev/null").c_str()); }

// Several runs of one phase as one: samples pooled, per-operation bus figures weighted by
// each run's operations.
struct Tally {
  std::vector<double> samples;
  double frames = 0, payload = 0, bits_worst = 0, bits_nominal = 0;
  std::uint64_t dropped = 0;
  std::string failure;
  void add(const Phase& p, const std::vector<double>& s, const std::string& error) {
    const double n = static_cast<double>(std::max<std::size_t>(p.s.n, 1));
    frames += p.frames_per_op * n;
    payload += p.payload_per_op * n;
    bits_worst += p.bits_worst_per_op * n;
    bits_nominal += p.bits_nominal_per_op * n;
    dropped += p.dropped;
    samples.insert(samples.end(), s.begin(), s.end());
    if (failure.empty()) failure = error;
  }
  Phase phase(std::string name) const {
    Phase p;
    p.name = std::move(name);
    p.s = summarize(samples);
    const double n = static_cast<double>(std::max<std::size_t>(p.s.n, 1));
    p.frames_per_op = frames / n;
    p.payload_per_op = payload / n;
    p.bits_worst_per_op = bits_worst / n;
    p.bits_nominal_per_op = bits_nominal / n;
    p.dropped = dropped;
    p.failure = failure;
    return p;
  }
};

// Under loss: the link's transfer beside ISO-TP's (one attempt: it has no recovery), and the
// link with the adaptive RTO beside the fixed 20 ms one (transfers and round trips).
void run_loss_phases(std::size_t size, std::vector<Phase>& out) {
  remove_loss_pair();
  sh(std::string("ip link add ") + kLossA + " type vxcan peer name " + kLossB + " && ip link set " + kLossA +
     " up && ip link set " + kLossB + " up");
  BusMonitor mon(kLossA);
  constexpr int kTransfers = 5, kRounds = 300;
  struct Run { int loss; LinkConfig::RtoMode mode; const char* label; };
  std::vector<Phase> rtts;
  for (const Run r : {Run{5, LinkConfig::RtoMode::Adaptive, "link, 5 % loss"}}) {
    set_loss(r.loss);
    Phase rtt;
    LinkResults lr = run_link(kLossA, kLossB, 50, kTransfers, size, mon, rtt, std::nullopt, r.label, r.mode);
    out.push_back(measured(std::string(r.label) + " large message", lr.transfer_s, mon));
    out.back().failure = lr.error;
    rtts.push_back(rtt);
  }
  mon.reset();
  try {
    out.push_back(measured("kernel ISO-TP gap 0, 5 % loss",
                           rig::bench::isotp_transfer_s(kLossA, kLossB, size, 1, true, 0x7B0, 0x7B1), mon));
  } catch (const std::exception& e) {
    out.push_back(measured("kernel ISO-TP gap 0, 5 % loss", {}, mon));
    out.back().failure = e.what();
  }
  // 20 %: adaptive and fixed RTO in alternation (kReps runs of each), so that a change in the
  // machine's load during the phase weighs on both alike.
  constexpr int kReps = 5;
  const Run at20[2] = {Run{20, LinkConfig::RtoMode::Adaptive, "link, 20 % loss, adaptive RTO"},
                       Run{20, LinkConfig::RtoMode::Fixed, "link, 20 % loss, fixed 20 ms RTO"}};
  Tally transfer[2], rtt[2];
  double rto_mean_us[2] = {0, 0};
  std::uint32_t rto_max_us[2] = {0, 0};
  set_loss(20);
  for (int rep = 0; rep < kReps; ++rep)
    for (int k = 0; k < 2; ++k) {
      Phase rp;
      LinkResults lr = run_link(kLossA, kLossB, kRounds / kReps, 2, size, mon, rp, std::nullopt,
                                at20[k].label, at20[k].mode);
      transfer[k].add(measured("", lr.transfer_s, mon), lr.transfer_s, lr.error);
      rtt[k].add(rp, lr.rtt_us, lr.error);
      rto_mean_us[k] += lr.planner_rto_mean_us / kReps;
      rto_max_us[k] = std::max(rto_max_us[k], lr.planner_rto_max_us);
    }
  for (int k = 0; k < 2; ++k) {
    out.push_back(transfer[k].phase(std::string(at20[k].label) + " large message"));
    Phase rp = rtt[k].phase(std::string(at20[k].label) + " ActionAssign->ExecReport");
    char note[112];
    std::snprintf(note, sizeof note, "planner RTO over the round trips: mean %.1f ms, max %.1f ms; %d runs alternating",
                  rto_mean_us[k] / 1e3, rto_max_us[k] / 1e3, kReps);
    rp.note = note;
    rtts.push_back(rp);
  }
  remove_loss_pair();
  // out[4..7]: the round trips of 5 %, (none for ISO-TP), 20 % adaptive, 20 % fixed.
  rtts[0].name += " (round trip)";
  out.push_back(rtts[0]);
  Phase none;
  none.name = "(ISO-TP has no round trip)";
  out.push_back(none);
  for (std::size_t i = 1; i < rtts.size(); ++i) {
    rtts[i].name += " (round trip)";
    out.push_back(rtts[i]);
  }
}

// CAN FD (--fd): a vcan of its own with MTU 72 (CANFD_MTU), the link with LinkConfig::fd
// (64-byte SegmentData frames, PROTOCOL.md §15) beside kernel ISO-TP over CAN FD (tx_dl 64,
// bit-rate switch), in the same run. Frames, goodput and bus time at 500 kbit/s / 2 Mbit/s
// (fd_bus_us_per_op: each frame's length by canfd_frame_bits).
constexpr const char* kFdIface = "rigfd0";
void run_fd_phases(int rtt_rounds, int transfers, std::size_t size, std::vector<Phase>& out, std::string& counters) {
  (void)std::system((std::string("ip link del ") + kFdIface + " 2>/dev/null").c_str());
  sh(std::string("ip link add ") + kFdIface + " type vcan && ip link set " + kFdIface + " mtu 72 && ip link set " +
     kFdIface + " up");
  BusMonitor mon(kFdIface, true);
  Phase rtt;
  LinkResults lr = run_link(kFdIface, kFdIface, rtt_rounds, transfers, size, mon, rtt, std::nullopt, "link, CAN FD",
                            LinkConfig::RtoMode::Adaptive, true);
  out.push_back(rtt);
  out.back().failure = lr.error;
  out.push_back(measured("link, CAN FD, large message (" + std::to_string(size) + " B)", lr.transfer_s, mon));
  out.back().failure = lr.error;
  counters = "link, CAN FD planner:      " + lr.planner_counters + "\nlink, CAN FD control host: " + lr.host_counters + "\n";
  for (const bool gap_zero : {false, true}) {
    mon.reset();
    const std::string name = gap_zero ? "kernel ISO-TP over CAN FD, frame gap 0" : "kernel ISO-TP over CAN FD, default gap";
    try {
      out.push_back(measured(name, rig::bench::isotp_transfer_s(kFdIface, kFdIface, size, transfers, gap_zero, 0x7B0,
                                                                0x7B1, true), mon));
    } catch (const std::exception& e) {
      out.push_back(measured(name, {}, mon));
      out.back().failure = e.what();
    }
  }
  (void)std::system((std::string("ip link del ") + kFdIface + " 2>/dev/null").c_str());
}

// CAN FD bus time: the arbitration phase at 500 kbit/s, the data phase at 2 Mbit/s.
constexpr double kFdNominalBps = 500e3, kFdDataBps = 2e6;
double fd_bus_us_per_op(const Phase& p, bool worst) {
  const BusMonitor::RateBits& b = p.rate_bits[worst];
  return (static_cast<double>(b.nominal) / kFdNominalBps + static_cast<double>(b.data) / kFdDataBps) * 1e6 /
         p.op_count;
}
// A transfer's goodput if the bus were the only limit [kB/s].
double fd_bus_kBps(const Phase& p, std::size_t size, bool worst) {
  const double us = fd_bus_us_per_op(p, worst);
  return us > 0 ? static_cast<double>(size) / us * 1e3 : 0.0;
}

std::string fmt(double v, int prec = 1) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}

// The results in PREFIX.json. Round trips in [us], transfers in [s] (each phase's "unit");
// numbers to 6 significant digits.
struct Results {
  std::string iface, peer_iface;
  bool in_vm = false;
  std::size_t size = 0;
  std::uint64_t retransmitted = 0, window_full = 0;
  std::string link_error;
  rig::bench::Summary raw_interleaved;
  const std::vector<Phase>* phases = nullptr;
  const std::vector<Phase>* loss = nullptr;
  std::string loss_error;
  const std::vector<Phase>* fd = nullptr;
  std::string fd_error;
};

std::string results_json(const Results& r) {
  using rig::json::Json;
  using rig::json::significant;
  Json phases = Json::array();
  for (std::size_t i = 0; i < r.phases->size(); ++i) {
    const Phase& p = (*r.phases)[i];
    phases.push_back({{"name", p.name},
                      {"unit", i >= kFirstTransfer ? "s" : "us"},
                      {"n", p.s.n},
                      {"median", significant(p.s.median)},
                      {"p99", significant(p.s.p99)},
                      {"min", significant(p.s.min)},
                      {"max", significant(p.s.max)},
                      {"mean", significant(p.s.mean)},
                      {"frames_per_op", significant(p.frames_per_op)},
                      {"payload_bytes_per_op", significant(p.payload_per_op)},
                      {"bus_bits_worst_per_op", significant(p.bits_worst_per_op)},
                      {"bus_bits_nominal_per_op", significant(p.bits_nominal_per_op)},
                      {"monitor_dropped", p.dropped},
                      {"failure", p.failure}});
  }
  // The loss and CAN FD phases: name, n, median, p99, frames_per_op, then their own fields.
  const auto short_phase = [](const Phase& p) -> Json {
    return {{"name", p.name},
            {"n", p.s.n},
            {"median", significant(p.s.median)},
            {"p99", significant(p.s.p99)},
            {"frames_per_op", significant(p.frames_per_op)}};
  };
  Json loss = Json::array();
  for (const Phase& p : *r.loss) {
    Json j = short_phase(p);
    j["failure"] = p.failure;
    loss.push_back(std::move(j));
  }
  Json fd = Json::array();
  for (const Phase& p : *r.fd) {
    Json j = short_phase(p);
    j["bus_us_per_op_500k_2M"] = Json::array({significant(fd_bus_us_per_op(p, false)), significant(fd_bus_us_per_op(p, true))});
    j["failure"] = p.failure;
    fd.push_back(std::move(j));
  }
  const Json doc = {{"interface", r.iface},
                    {"peer_interface", r.peer_iface},
                    {"in_vm", r.in_vm},
                    {"message_bytes", r.size},
                    {"link_retransmissions", r.retransmitted},
                    {"link_window_full", r.window_full},
                    {"link_error", r.link_error},
                    {"raw_interleaved",
                     {{"n", r.raw_interleaved.n},
                      {"median", significant(r.raw_interleaved.median)},
                      {"p99", significant(r.raw_interleaved.p99)}}},
                    {"phases", std::move(phases)},
                    {"loss_phases", std::move(loss)},
                    {"loss_error", r.loss_error},
                    {"fd_phases", std::move(fd)},
                    {"fd_error", r.fd_error}};
  return rig::json::text(doc, 2) + "\n";
}

}  // namespace

int main(int argc, char** argv) {
  std::string iface = "vcan0", peer_iface, prefix = "out/bench-link";
  int rtt_rounds = 1000, transfers = 20;
  bool loss_phases = true;
  bool fd_phases = false;
  std::vector<Phase> fd;
  std::string fd_error, fd_counters;
  std::vector<Phase> loss;
  std::string loss_error;
  std::size_t size = 4096;
  CLI::App app{"", "bench-link"};
  rig::cli::configure(app, kDescription, "");
  app.add_option("--iface", iface, "the SocketCAN interface (default vcan0)")->type_name("IF");
  app.add_option("--peer-iface", peer_iface,
                 "the other end's interface on the same bus (default: --iface; e.g. can1 beside can0, "
                 "two controllers)")->type_name("IF");
  rig::cli::add_converted(app, "--rtt", rtt_rounds, rig::cli::range_form<int>("N", 1, 1000000),
                          "round trips per method (default 1000)");
  rig::cli::add_converted(app, "--goodput", transfers, rig::cli::range_form<int>("N", 1, 10000),
                          "transfers per method (default 20)");
  rig::cli::add_converted(app, "--size", size, rig::cli::range_form<std::size_t>("BYTES", 1, kMaxLargeMessage),
                          "the large message's size [bytes] (default 4096)");
  app.add_flag("--fd", fd_phases,
               "also CAN FD: the link with 64-byte frames beside kernel ISO-TP over CAN FD, on a vcan "
               "rigfd0 with MTU 72 (needs root)");
  app.add_flag("!--no-loss", loss_phases,
               "skip the phases under netem loss (5 % and 20 %; they need root and tc)");
  app.add_option("--out", prefix, "write PREFIX.txt and PREFIX.json (default out/bench-link)")->type_name("PREFIX");
  if (const auto status = rig::cli::parse(app, argc, argv, kBadUsage)) return *status;
  if (peer_iface.empty()) peer_iface = iface;
  rig::bench::pin_this_thread(rig::bench::kRequesterCpu);  // the requesting side (bench_support.hpp)

  std::vector<Phase> phases;
  rig::bench::Summary raw_interleaved;  // bare ping-pongs run between the plain link's round trips
  std::string link_error;
  std::uint64_t retransmitted = 0, window_full = 0;
  std::string link_counters;
  try {
    BusMonitor mon(iface);
    mon.reset();
    phases.push_back(measured("raw CAN_RAW ping-pong",
                              rig::bench::raw_ping_pong_us(iface, peer_iface, rtt_rounds, 0x7A0, 0x7A1, kWarmupRounds,
                                                                           [&mon] { mon.reset(); }),
                              mon));
    // The plain link, then the same with a key (a fixed one: nothing here is secret).
    std::vector<Phase> transfers_phases;
    raw_interleaved = {};
    for (const bool auth : {false, true}) {
      const std::string label = auth ? "link+auth" : "link";
      std::optional<AuthKey> key;
      if (auth) key = AuthKey{};
      Phase link_rtt;
      LinkResults lr = run_link(iface, peer_iface, rtt_rounds, transfers, size, mon, link_rtt, key, label,
                                LinkConfig::RtoMode::Adaptive, false, !auth);
      phases.push_back(link_rtt);
      if (!auth) raw_interleaved = rig::bench::summarize(lr.raw_interleaved_us);
      transfers_phases.push_back(measured(label + " large message (" + std::to_string(size) + " B)",
                                          lr.transfer_s, mon));
      if (link_error.empty()) link_error = lr.error;
      retransmitted += lr.retransmitted;
      window_full += lr.window_full;
      link_counters += label + " planner:      " + lr.planner_counters + "\n" + label +
                       " control host: " + lr.host_counters + "\n";
    }
    phases.insert(phases.end(), transfers_phases.begin(), transfers_phases.end());
    // ISO-TP has no retransmission: on a controller whose 10-frame queue fills (frame gap
    // 0 at the bit rate) the kernel's transfer can fail; that is a result, not a crash.
    for (const bool gap_zero : {false, true}) {
      mon.reset();
      const std::string name = gap_zero ? "kernel ISO-TP, frame gap 0" : "kernel ISO-TP, default 50 us frame gap";
      try {
        phases.push_back(measured(
            name, rig::bench::isotp_transfer_s(iface, peer_iface, size, transfers, gap_zero, 0x7B0, 0x7B1), mon));
      } catch (const std::exception& e) {
        phases.push_back(measured(name, {}, mon));
        phases.back().failure = e.what();
      }
    }
    if (fd_phases) {
      try {
        run_fd_phases(rtt_rounds, transfers, size, fd, fd_counters);
      } catch (const std::exception& e) {
        fd_error = e.what();
        fd.clear();
      }
    }
    if (loss_phases) {
      try {
        run_loss_phases(size, loss);
      } catch (const std::exception& e) {  // no tc, not root: the other figures still stand
        loss_error = e.what();
        loss.clear();
        remove_loss_pair();
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench-link: %s\n", e.what());
    return 1;
  }

  const bool in_vm = std::getenv("CANVM") != nullptr;
  std::ostringstream txt;
  txt << "bench-link on " << iface << (peer_iface != iface ? " <-> " + peer_iface : std::string()) << (in_vm ? " (inside tools/canvm: QEMU TCG, hpet clock; "
                                               "compare ratios, not absolute times)" : "")
      << "\n\nround trip [us]                        n  median     p99     min     max  frames/op\n";
  for (std::size_t i = 0; i < phases.size(); ++i) {
    const Phase& p = phases[i];
    const bool transfer = i >= kFirstTransfer;
    if (i == kFirstTransfer) {
      txt << "\ntransfer of " << size
          << " B                     n  goodput[kB/s] median  p99[ms]  frames/op  bus kB/s @500k (worst..nominal)  @1M\n";
    }
    char line[256];
    if (!transfer) {
      std::snprintf(line, sizeof line, "%-36s %6zu %7.1f %7.1f %7.1f %7.1f %9.2f\n", p.name.c_str(),
                    p.s.n, p.s.median, p.s.p99, p.s.min, p.s.max, p.frames_per_op);
    } else {
      const double goodput = p.s.median > 0 ? static_cast<double>(size) / p.s.median / 1000 : 0;
      // Goodput if the bus were the only limit: message bytes / bus time of its frames.
      auto bus = [&](double bits, double rate) {
        return bits > 0 ? static_cast<double>(size) / (bits / rate) / 1000 : 0;
      };
      std::snprintf(line, sizeof line, "%-36s %6zu %13.1f %8.2f %10.1f %12.1f..%-12.1f %6.1f..%.1f\n",
                    p.name.c_str(), p.s.n, goodput, p.s.p99 * 1e3, p.frames_per_op,
                    bus(p.bits_worst_per_op, 500e3), bus(p.bits_nominal_per_op, 500e3),
                    bus(p.bits_worst_per_op, 1e6), bus(p.bits_nominal_per_op, 1e6));
    }
    txt << line;
    if (!p.failure.empty()) txt << "  (failed: " << p.failure << ")\n";
    if (p.dropped > 0) txt << "  (monitor dropped " << p.dropped << " frames: frames/op is low)\n";
  }
  auto ratio = [&](std::size_t a, std::size_t b) {
    return phases[a].s.median > 0 && phases[b].s.median > 0 ? fmt(phases[a].s.median / phases[b].s.median, 2) + "x"
                                                            : std::string("n/a");
  };
  auto frames_ratio = [&](std::size_t a, std::size_t b) {
    return phases[b].frames_per_op > 0 ? fmt(phases[a].frames_per_op / phases[b].frames_per_op, 2) + "x"
                                       : std::string("n/a");
  };
  // Phases: 0 raw, 1 link, 2 link+auth round trips; 3 link, 4 link+auth, 5-6 ISO-TP transfers.
  txt << "\nlink round trip / raw ping-pong (median): " << ratio(1, 0) << "\n"
      << "link round trip / raw ping-pong interleaved with it (blocks of " << kRawBlock << ", median "
      << fmt(raw_interleaved.median) << " us of " << raw_interleaved.n << "): "
      << (raw_interleaved.median > 0 && phases.size() > 1 ? fmt(phases[1].s.median / raw_interleaved.median, 2) + "x" : std::string("n/a"))
      << "\n"
      << "authenticated / plain link: round trip " << ratio(2, 1) << ", frames per round trip "
      << frames_ratio(2, 1) << "; transfer time " << ratio(4, 3) << ", frames per transfer "
      << frames_ratio(4, 3) << "\n"
      << "link transfer time / ISO-TP (median): " << ratio(3, 5) << " default gap, " << ratio(3, 6)
      << " gap 0\n";
  if (!loss.empty()) {
    // loss: 0 link 5 %, 1 ISO-TP 5 %, 2 link 20 % adaptive, 3 link 20 % fixed (each with its
    // round-trip phase after it: +4).
    txt << "\nunder netem loss on a vxcan pair " << kLossA << " <-> " << kLossB << " (every frame, both directions)\n"
        << "phase                                        n  median     p99    mean  frames/op\n";
    for (const Phase& p : loss) {
      if (p.name.rfind("(", 0) == 0) continue;  // a placeholder that keeps the indices fixed
      char line[256];
      const bool transfer = p.name.find("round trip") == std::string::npos;
      const double k = transfer ? 1e3 : 1.0;
      std::snprintf(line, sizeof line, "%-42s %4zu %7.1f %7.1f %7.1f %9.1f %s\n", p.name.c_str(), p.s.n,
                    p.s.median * k, p.s.p99 * k, p.s.mean * k, p.frames_per_op,
                    transfer ? "[ms per transfer]" : "[us]");
      txt << line;
      if (!p.failure.empty()) txt << "  (failed: " << p.failure << ")\n";
      if (!p.note.empty()) txt << "  (" << p.note << ")\n";
    }
    auto goodput = [&](const Phase& p) { return p.s.n > 0 && p.s.median > 0 ? static_cast<double>(size) / p.s.median / 1000 : 0.0; };
    txt << "goodput at 5 % loss: link " << fmt(goodput(loss[0])) << " kB/s, ISO-TP " << fmt(goodput(loss[1]))
        << " kB/s (ISO-TP loses the whole message with any frame)\n"
        << "at 20 % loss, adaptive / fixed 20 ms RTO: transfer time "
        << (loss[3].s.median > 0 ? fmt(loss[2].s.median / loss[3].s.median, 2) + "x" : std::string("n/a"))
        << ", round trip p99 " << (loss[7].s.p99 > 0 ? fmt(loss[6].s.p99 / loss[7].s.p99, 2) + "x" : std::string("n/a"))
        << ", median " << (loss[7].s.median > 0 ? fmt(loss[6].s.median / loss[7].s.median, 2) + "x" : std::string("n/a"))
        << ", mean " << (loss[7].s.mean > 0 ? fmt(loss[6].s.mean / loss[7].s.mean, 2) + "x" : std::string("n/a")) << "\n";
  }
  if (!loss_error.empty()) txt << "\nphases under loss not run: " << loss_error << "\n";
  if (!fd.empty()) {
    // fd: 0 link round trip, 1 link transfer, 2 ISO-TP FD default gap, 3 ISO-TP FD gap 0.
    txt << "\nCAN FD on " << kFdIface << " (MTU 72; link with LinkConfig::fd, PROTOCOL.md §15; ISO-TP tx_dl 64, BRS)\n"
        << "bus time per op at " << fmt(kFdNominalBps / 1e3, 0) << " kbit/s arbitration / " << fmt(kFdDataBps / 1e6, 0)
        << " Mbit/s data phase (ISO 11898-1:2015 frame lengths, tools/bench_support.cpp; no stuffing..worst case)\n"
        << "phase                                        n  median     p99  goodput[kB/s]  frames/op  bus us/op         bus kB/s\n";
    for (std::size_t i = 0; i < fd.size(); ++i) {
      const Phase& p = fd[i];
      const bool transfer = i > 0;
      char line[320];
      std::snprintf(line, sizeof line, "%-42s %4zu %7.1f %7.1f %14.1f %10.1f  %7.1f..%-7.1f %s %s\n", p.name.c_str(),
                    p.s.n, transfer ? p.s.median * 1e3 : p.s.median, transfer ? p.s.p99 * 1e3 : p.s.p99,
                    transfer && p.s.median > 0 ? static_cast<double>(size) / p.s.median / 1000 : 0.0, p.frames_per_op,
                    fd_bus_us_per_op(p, false), fd_bus_us_per_op(p, true),
                    transfer ? (fmt(fd_bus_kBps(p, size, true)) + ".." + fmt(fd_bus_kBps(p, size, false))).c_str() : "   -",
                    transfer ? "[ms per transfer]" : "[us]");
      txt << line;
      if (!p.failure.empty()) txt << "  (failed: " << p.failure << ")\n";
    }
    auto r = [&](std::size_t a, std::size_t b, bool frames) {
      const double x = frames ? fd[a].frames_per_op : fd[a].s.median, y = frames ? fd[b].frames_per_op : fd[b].s.median;
      return y > 0 && x > 0 ? fmt(x / y, 2) + "x" : std::string("n/a");
    };
    const auto bus_ratio = [&](std::size_t a, std::size_t b) {
      const double y = fd_bus_us_per_op(fd[b], false);
      return y > 0 ? fmt(fd_bus_us_per_op(fd[a], false) / y, 2) + "x" : std::string("n/a");
    };
    txt << "CAN FD: link bus time per message / ISO-TP over FD's: " << bus_ratio(1, 3)
        << " (no stuffing); per round trip / the same pair on classic CAN at " << fmt(kFdNominalBps / 1e3, 0)
        << " kbit/s: " << (phases[1].bits_nominal_per_op > 0
                               ? fmt(fd_bus_us_per_op(fd[0], false) / (phases[1].bits_nominal_per_op / kFdNominalBps * 1e6), 2) + "x"
                               : std::string("n/a"))
        << "\n";
    txt << "CAN FD: link frames per message / ISO-TP over FD's: " << r(1, 3, true) << "; transfer time / ISO-TP FD: "
        << r(1, 2, false) << " default gap, " << r(1, 3, false) << " gap 0; link frames per message FD / classic: "
        << (phases[3].frames_per_op > 0 ? fmt(fd[1].frames_per_op / phases[3].frames_per_op, 3) + "x" : std::string("n/a"))
        << "\n" << fd_counters;
  }
  if (!fd_error.empty()) txt << "\nCAN FD phases not run: " << fd_error << "\n";
  txt << "\nlink frames per 4 KiB message / ISO-TP's (no loss): " << frames_ratio(3, 6) << "\n";
  txt << "link retransmissions during the run: " << retransmitted
      << "; planner sends refused (window full): " << window_full << "\n\nlink counters\n"
      << link_counters;
  if (!link_error.empty()) txt << "LINK ERROR: " << link_error << "\n";

  std::fputs(txt.str().c_str(), stdout);
  const std::filesystem::path out_prefix(prefix);
  if (out_prefix.has_parent_path()) {
    std::error_code ec;
    std::filesystem::create_directories(out_prefix.parent_path(), ec);
  }
  std::ofstream(prefix + ".txt") << txt.str();
  std::ofstream(prefix + ".json") << results_json({.iface = iface, .peer_iface = peer_iface, .in_vm = in_vm,
                                                    .size = size, .retransmitted = retransmitted,
                                                    .window_full = window_full, .link_error = link_error,
                                                    .raw_interleaved = raw_interleaved, .phases = &phases,
                                                    .loss = &loss, .loss_error = loss_error, .fd = &fd,
                                                    .fd_error = fd_error});
  if (!std::ifstream(prefix + ".json")) {
    std::fprintf(stderr, "bench-link: cannot write %s.json\n", prefix.c_str());
    return 1;
  }
  std::printf("wrote %s.txt and %s.json\n", prefix.c_str(), prefix.c_str());
  return link_error.empty() ? 0 : 1;
}
