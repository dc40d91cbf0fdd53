// canforge: a hostile node that forges Auth frames (link/PROTOCOL.md §11.7, issue 26). For
// every genuine Auth frame it hears it sends one of its own at once: the same CAN id and
// byte 0 (so it pairs with the same kind of frame: for a heartbeat, the next one of the
// session), a made-up 48-bit MAC and a valid crc8. It cannot know the key, so none of its
// frames can verify; the link must count each one (bad-mac or unexpected-mac) and take
// nothing else with it: no genuine frame lost, the link up, the run as without it.
//
// It sends about as many frames as the rig's Auth frames (~10-100 frames/s), far from a
// flood (tools/canflood): what it shows is that one well-placed forgery per genuine frame
// costs the link nothing.
#include <poll.h>

#include <cstdio>
#include <ctime>
#include <fstream>
#include <random>
#include <string>

#include <nlohmann/json.hpp>

#include "link/can_id.hpp"
#include "link/messages.hpp"
#include "link/socketcan_transport.hpp"
#include "util/cli.hpp"
#include "util/exit_status.hpp"
#include "util/stop_signal.hpp"

namespace {

using namespace rig::link;

const char* const kDescription =
    "usage: canforge --iface IFACE [--node N] [--seed N] [--seconds S] [--stats FILE]\n"
    "  A hostile node: answers every Auth frame it hears on IFACE with a forged one (same id\n"
    "  and byte 0, a random MAC, a valid crc8), until S seconds pass or SIGTERM/SIGINT.\n";
const std::string kFooter = rig::exit_status_footer(
    {{rig::ExitStatus::Ok, "done"}, {rig::ExitStatus::BadInput, "bad usage or the interface cannot be opened"}});
constexpr int kBadUsage = rig::code(rig::ExitStatus::BadInput);
constexpr int kPollGrain_ms = 100;  // how often a stop or the end of --seconds is noticed

double seconds_since(const timespec& t0) {
  timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<double>(t.tv_sec - t0.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec - t0.tv_nsec);
}

// The forged twin of a genuine Auth frame: its MAC bytes (1..6) drawn anew, never equal to
// the genuine ones, and the crc8 made over them.
CanFrame forge(const CanFrame& genuine, std::mt19937_64& rng) {
  CanFrame f = genuine;
  do {
    for (std::size_t i = 1; i <= kMacBytes; ++i) f.data[i] = static_cast<std::uint8_t>(rng());
  } while (f.data == genuine.data);
  f.data[f.len - 1] = frame_crc8(f);
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  std::string iface, stats_path;
  double seconds = 0.0;
  int node = 0;
  std::uint64_t seed = 1;
  CLI::App app{"", "canforge"};
  rig::cli::configure(app, kDescription, kFooter);
  app.add_option("--iface", iface, "the SocketCAN interface to listen and forge on")->type_name("IFACE")->required();
  rig::cli::add_converted(app, "--node", node, rig::cli::range_form<int>("N", 0, kMaxNodeId),
                          "forge only for control host node N (default 0: every node)");
  rig::cli::add_converted(app, "--seed", seed, rig::cli::number_form<std::uint64_t>("N", "an unsigned integer"),
                          "seed of the made-up MACs (default 1)");
  rig::cli::add_converted(app, "--seconds", seconds,
                          rig::cli::number_form<double>("S", "seconds >= 0", [](double t) { return t >= 0; }),
                          "stop after S seconds (default: run until signalled)");
  app.add_option("--stats", stats_path, "write what it heard and forged as JSON on exit")->type_name("FILE");
  if (const auto status = rig::cli::parse(app, argc, argv, kBadUsage)) return *status;

  SocketCanOptions opts{.interface = iface, .filters = {}, .receive_error_frames = false};
  opts.filters.push_back(to_id_filter(kRigRxFilter));
  SocketCanTransport can(opts);
  if (!can.is_open()) {
    std::fprintf(stderr, "canforge: %s\n", can.open_error().c_str());
    return kBadUsage;
  }
  rig::util::catch_stop_signals();

  std::mt19937_64 rng(seed);
  std::uint64_t heard_auth = 0, forged = 0, would_block = 0, failed = 0;
  timespec t0;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  while (!rig::util::stop_requested() && (seconds <= 0.0 || seconds_since(t0) < seconds)) {
    pollfd p{can.fd(), POLLIN, 0};
    if (::poll(&p, 1, kPollGrain_ms) <= 0) continue;
    CanFrame heard;
    while (can.receive(heard)) {
      DecodedFrame d;
      if (decode_frame(heard, d) != FrameError::None || d.type != MsgType::Auth) continue;
      if (node != 0 && d.node != node) continue;
      ++heard_auth;
      const SendResult r = can.send(forge(heard, rng));
      if (r == SendResult::Sent) ++forged;
      else if (r == SendResult::WouldBlock) ++would_block;
      else ++failed;
    }
  }
  const nlohmann::json stats = {{"heard_auth", heard_auth}, {"forged", forged},
                                {"would_block", would_block}, {"failed", failed},
                                {"seconds", seconds_since(t0)}};
  std::printf("canforge: %s: %s\n", iface.c_str(), stats.dump().c_str());
  if (!stats_path.empty()) std::ofstream(stats_path) << stats.dump() << "\n";
  return rig::code(rig::ExitStatus::Ok);
}
