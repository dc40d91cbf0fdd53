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

namespace {

using namespace rig::link;

void usage(std::FILE* out) {
  std::fputs(
      "usage: tools/candecode [--live IFACE [--count N] [--seconds S]] [FILE|-]\n"
      "  Decodes rig link frames into one line each. Reads a candump -L log from FILE, or\n"
      "  from stdin when FILE is '-' or absent; with --live, listens on IFACE (SocketCAN,\n"
      "  every id, error frames included) until interrupted, N frames or S seconds.\n"
      "  Repeated sequenced frames are marked '(repeat)'. Unreadable log lines go to stderr\n"
      "  as source:line:col and make the exit status 1.\n",
      out);
}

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
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "candecode: %s needs a value (see --help)\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "-h" || a == "--help") {
      usage(stdout);
      return 0;
    } else if (a == "--live") {
      live = value();
    } else if (a == "--count" || a == "--seconds") {
      const std::string v = value();
      char* end = nullptr;
      const double d = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0' || d < 0) {
        std::fprintf(stderr, "candecode: %s wants a non-negative number, not '%s'\n", a.c_str(),
                     v.c_str());
        return 2;
      }
      if (a == "--count") {
        count = static_cast<long>(d);
      } else {
        seconds = d;
      }
    } else if (a.size() > 1 && a[0] == '-') {
      std::fprintf(stderr, "candecode: unknown option '%s' (see --help)\n", a.c_str());
      return 2;
    } else if (file.empty()) {
      file = a;
    } else {
      std::fprintf(stderr, "candecode: more than one input ('%s', '%s')\n", file.c_str(), a.c_str());
      return 2;
    }
  }
  if (!live.empty()) {
    if (!file.empty()) {
      std::fprintf(stderr, "candecode: --live and a FILE are exclusive\n");
      return 2;
    }
    return decode_live(live, count, seconds);
  }
  if (file.empty() || file == "-") return decode_log(std::cin, "<stdin>");
  std::ifstream in(file);
  if (!in) {
    std::fprintf(stderr, "candecode: cannot read %s: %s\n", file.c_str(), std::strerror(errno));
    return 1;
  }
  return decode_log(in, file);
}
