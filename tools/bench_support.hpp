// Pieces of tools/bench-link that need no link protocol: statistics, the bare CAN_RAW
// ping-pong baseline, kernel ISO-TP goodput, a bus monitor that counts frames and their
// bus time. Benchmark code only (threads, vectors); not part of rig_link.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "link/socketcan_transport.hpp"

namespace rig::bench {

struct Summary {
  std::size_t n = 0;
  double median = 0, p99 = 0, min = 0, max = 0, mean = 0;
};
Summary summarize(std::vector<double> samples);

double now_s();  // steady clock [s]

// Pins the calling thread to CPU `cpu` when the machine has more than `cpu` CPUs (else
// nothing). The benchmarks put the requesting side on CPU 0 and the answering side and the
// bus monitor on CPU 1, for the bare ping-pong and the link alike: where the scheduler puts
// two threads (one vCPU or two, a wake-up by context switch or by IPI) moved the VM's
// round-trip medians by 2x between runs.
void pin_this_thread(unsigned cpu);
constexpr unsigned kRequesterCpu = 0, kAnswererCpu = 1;

// The bits of one CAN frame with an 11-bit id on the cable, split by the rate they are sent
// at: `nominal` at the arbitration (nominal) bit rate, `data` at the data bit rate (0 for a
// classic frame, and for a CAN FD frame without bit-rate switch add it to nominal).
struct FrameBits {
  std::uint32_t nominal = 0, data = 0;
};
// A classic frame of n data bytes (can-utils' canframelen: 47 + 8n without stuffing, 55 + 10n
// worst case; interframe space included).
FrameBits classic_frame_bits(std::size_t n, bool worst_case_stuffing);
// A CAN FD frame of n data bytes (n one of 0..8, 12, 16, 20, 24, 32, 48, 64), ISO 11898-1:2015
// FBFF, with the rate switch at BRS and back at the CRC delimiter. Formula and reference
// in bench_support.cpp.
FrameBits canfd_frame_bits(std::size_t n, bool worst_case_stuffing);
// Time on the cable [s] of `bits` at the two rates.
inline double bus_time_s(const FrameBits& bits, double nominal_bps, double data_bps) {
  return bits.nominal / nominal_bps + bits.data / data_bps;
}

// Counts every frame on the interface from its own thread (so its socket never overflows
// while a phase runs); bits follow can-utils' canframelen rules for 11-bit ids (47 + 8n
// without stuffing, 55 + 10n worst case, 3-bit interframe space included) for classic
// frames; with can_fd, each frame's bits at the two rates are summed as well
// (classic_frame_bits / canfd_frame_bits), for the bus time of a CAN FD phase.
class BusMonitor {
 public:
  // can_fd: CAN FD frames counted too (the interface's MTU must be 72). bits_nominal() and
  // bits_worst() are classic CAN's (meaningless for CAN FD frames); rate_bits() sums every
  // frame's FrameBits, classic or FD.
  explicit BusMonitor(const std::string& iface, bool can_fd = false);
  ~BusMonitor();
  BusMonitor(const BusMonitor&) = delete;
  BusMonitor& operator=(const BusMonitor&) = delete;
  void drain();  // waits until the thread has read everything queued so far
  void reset();  // drain, then zero the tallies
  // Frames with lo <= id <= hi are not counted (a baseline's frames interleaved with a
  // measured phase's); ignore_ids(1, 0) counts everything again.
  void ignore_ids(std::uint32_t lo, std::uint32_t hi) {
    ignore_lo_ = lo;
    ignore_hi_ = hi;
  }
  std::uint64_t frames() const { return frames_ - base_frames_; }
  std::uint64_t payload_bytes() const { return payload_ - base_payload_; }
  std::uint64_t bits_nominal() const { return frames() * 47 + 8 * payload_bytes(); }
  std::uint64_t bits_worst() const { return frames() * 55 + 10 * payload_bytes(); }
  std::uint64_t dropped() const { return dropped_ - base_dropped_; }
  // Bits at the nominal and at the data rate of every frame since reset(), with no stuff
  // bits (worst false) or the worst case.
  struct RateBits {
    std::uint64_t nominal = 0, data = 0;
  };
  RateBits rate_bits(bool worst) const;

 private:
  void run();
  link::SocketCanTransport link_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> frames_{0}, payload_{0}, dropped_{0}, idle_rounds_{0};
  std::atomic<std::uint32_t> ignore_lo_{1}, ignore_hi_{0};
  // [0] without stuffing, [1] worst case: bits at the nominal rate, at the data rate
  std::atomic<std::uint64_t> nominal_bits_[2]{}, data_bits_[2]{};
  std::uint64_t base_frames_ = 0, base_payload_ = 0, base_dropped_ = 0;
  std::uint64_t base_nominal_bits_[2]{}, base_data_bits_[2]{};
  std::thread thread_;
};

// Bare CAN_RAW: one socket on `iface` sends an 8-byte ping (id ping_id), a second thread's
// socket on `peer_iface` (the same interface, or the other controller on the bus) answers
// with pong_id; round trip per ping [us]. The first `warmup` pings are not measured;
// after_warmup (if set) runs between them and the measured ones (a bus monitor's reset).
std::vector<double> raw_ping_pong_us(const std::string& iface, const std::string& peer_iface, int iterations,
                                     std::uint32_t ping_id, std::uint32_t pong_id, int warmup = 0,
                                     const std::function<void()>& after_warmup = {});

// Kernel ISO-TP: SOCK_DGRAM CAN_ISOTP sockets (tx_id -> rx_id; the sender on iface, the
// receiver on peer_iface), one PDU of `size` bytes per round, time from write() to the
// receiver's read() of the whole PDU [s].
// txtime_zero: CAN_ISOTP_FRAME_TXTIME_ZERO instead of the kernel's default 50 us N_As gap.
// Throws std::runtime_error with the reason when the sockets cannot be made.
std::vector<double> isotp_transfer_s(const std::string& iface, const std::string& peer_iface, std::size_t size,
                                     int rounds,
                                     bool txtime_zero, std::uint32_t tx_id, std::uint32_t rx_id,
                                     bool can_fd = false);  // CAN FD: mtu 72, tx_dl 64, BRS

}  // namespace rig::bench
