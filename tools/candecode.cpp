// candecode: a candump -L log (file or stdin) or a live interface -> one readable line per
// frame: "(timestamp) iface <describe_frame text>". A sequenced frame identical to one seen
// earlier on the same interface is marked "(repeat)": a retransmission or a duplicate.
// Malformed frames are printed as such (describe_frame says MALFORMED and why); an
// unreadable log line is reported as "source:line:col: message" on stderr and skipped,
// and the exit status is then 1.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "link/candump_log.hpp"
#include "link/describe.hpp"
#include "link/messages.hpp"
#include "link/socketcan_transport.hpp"
#include "util/cli.hpp"

namespace {

using namespace rig::link;

const char* const kDescription =
    "usage: tools/candecode [--live IFACE [--count N] [--seconds S]] [FILE|-]\n"
    "  Decodes rig link frames into one line each. Reads a candump -L log from FILE, or\n"
    "  from stdin when FILE is '-' or absent; with --live, listens on IFACE (SocketCAN,\n"
    "  every id, error frames included) until interrupted, N frames or S seconds.\n"
    "  Repeated sequenced frames are marked '(repeat)'. Unreadable log lines go to stderr\n"
    "  as source:line:col and make the exit status 1.\n";
constexpr int kBadUsage = 2;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

// Remembers the last kHistory sequenced frames per interface to mark repeats. Tool-side
// state, allocation allowed.
class RepeatTracker {
 public:
  bool seen_before(std::string_view iface, const CanFrame& f) {
    DecodedFrame d;
    if (decode_frame(f, d) != FrameError::None) return false;
    if (d.type == MsgType::Heartbeat || d.type == MsgType::Ack) return false;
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
    std::array<std::uint8_t, 8> data;
    bool operator==(const Key&) const = default;
  };
  std::map<std::string, std::vector<Key>> history_;
};

void print_line(const CandumpRecord& r, RepeatTracker& repeats) {
  char ts[40];
  std::snprintf(ts, sizeof ts, "(%010llu.%06llu)",
                static_cast<unsigned long long>(r.timestamp_us / 1000000u),
                static_cast<unsigned long long>(r.timestamp_us % 1000000u));
  std::string line = std::string(ts) + " " + std::string(r.interface) + " " + describe_frame(r.frame);
  if (r.direction == FrameDirection::Sent) line += " [sent]";
  if (repeats.seen_before(r.interface, r.frame)) line += " (repeat)";
  std::puts(line.c_str());
}

int decode_log(std::istream& in, const std::string& source) {
  CandumpReader reader(in, source);
  RepeatTracker repeats;
  CandumpRecord r;
  int bad_lines = 0;
  for (;;) {
    if (reader.next(r)) {
      print_line(r, repeats);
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

int decode_live(const std::string& iface, long count, double seconds) {
  {
    SocketCanTransport can(iface);
    if (!can.is_open()) {
      std::fprintf(stderr, "candecode: %s\n", can.open_error().c_str());
      return 1;
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    RepeatTracker repeats;
    const std::uint64_t end_us =
        seconds > 0 ? realtime_now_us() + static_cast<std::uint64_t>(seconds * 1e6) : 0;
    long n = 0;
    CanFrame f;
    while (!g_stop && (count <= 0 || n < count)) {
      if (end_us != 0 && realtime_now_us() >= end_us) break;
      if (!can.receive(f)) {
        can.wait_readable(100);
        continue;
      }
      CandumpRecord r;
      r.timestamp_us = f.timestamp_us;
      r.interface = iface;
      r.frame = f;
      print_line(r, repeats);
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
  std::string live, file;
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
  app.add_option("file", file, "a candump -L log; '-' or absent: stdin")->type_name("FILE|-")->excludes(live_option);
  if (const auto status = rig::cli::parse(app, argc, argv, kBadUsage)) return *status;
  if (!live.empty()) return decode_live(live, count, seconds);
  if (file.empty() || file == "-") return decode_log(std::cin, "<stdin>");
  std::ifstream in(file);
  if (!in) {
    std::fprintf(stderr, "candecode: cannot read %s: %s\n", file.c_str(), std::strerror(errno));
    return 1;
  }
  return decode_log(in, file);
}
