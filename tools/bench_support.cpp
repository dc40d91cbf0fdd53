#include "tools/bench_support.hpp"

#include <pthread.h>
#include <sched.h>

#include <linux/can.h>
#include <linux/can/isotp.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <numeric>
#include <stdexcept>
#include <thread>

namespace rig::bench {

Summary summarize(std::vector<double> v) {
  Summary s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.n = v.size();
  s.min = v.front();
  s.max = v.back();
  s.median = v.size() % 2 ? v[v.size() / 2] : (v[v.size() / 2 - 1] + v[v.size() / 2]) / 2;
  const std::size_t p99 = static_cast<std::size_t>(0.99 * static_cast<double>(v.size() - 1) + 0.5);
  s.p99 = v[std::min(p99, v.size() - 1)];
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  return s;
}

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

FrameBits classic_frame_bits(std::size_t n, bool worst_case_stuffing) {
  const auto bytes = static_cast<std::uint32_t>(n);
  return {worst_case_stuffing ? 55 + 10 * bytes : 47 + 8 * bytes, 0};
}

// CAN FD frame length, base format (11-bit id), from the fields of ISO 11898-1:2015 §10.4
// (frame fields) and §10.5 (frame coding: dynamic stuffing up to the data field, fixed stuff
// bits in the CRC field of an FD frame):
//   nominal rate: SOF 1, id 11, RRS 1, IDE 1, FDF 1, res 1, BRS 1           = 17
//                 CRC delimiter 1, ACK slot 1, ACK delimiter 1, EOF 7, IFS 3 = 13
//   data rate:    ESI 1, DLC 4, data 8n, stuff count 4 (3-bit gray count + parity),
//                 CRC 17 (n <= 16) or 21 (n > 16), fixed stuff bits: one before the stuff
//                 count and one after every 4 bits of stuff count + CRC (1 + floor((4 + CRC) / 4):
//                 6 for CRC-17, 7 for CRC-21)
// so nominal = 30 and data = 5 + 8n + 4 + 17 + 6 = 32 + 8n (n <= 16) or 37 + 8n, stuff bits
// aside. The rate switches at the sample points of BRS and of the CRC delimiter; each of
// the two bits is counted wholly at the nominal rate. Dynamic stuff bits, as for a classic
// frame: none, or the worst case of one after every 4 bits past the first of the
// dynamically stuffed span SOF .. last data bit (22 + 8n bits: floor((21 + 8n) / 4)); of
// those, floor((17 - 1) / 4) = 4 fall in the 17 nominal-rate bits (SOF .. BRS) and the rest
// in the data phase. (The CRC field has only the fixed stuff bits.)
FrameBits canfd_frame_bits(std::size_t n, bool worst_case_stuffing) {
  constexpr std::uint32_t kArbitrationHead = 17, kTail = 13;   // SOF .. BRS; CRC delim .. IFS
  constexpr std::uint32_t kEsiDlc = 5, kStuffCount = 4;
  const auto bytes = static_cast<std::uint32_t>(n);
  const std::uint32_t crc = bytes <= 16 ? 17 : 21;
  const std::uint32_t fixed_stuff = 1 + (kStuffCount + crc) / 4;
  FrameBits b{kArbitrationHead + kTail, kEsiDlc + 8 * bytes + kStuffCount + crc + fixed_stuff};
  if (worst_case_stuffing) {
    const std::uint32_t dynamic_span = kArbitrationHead + kEsiDlc + 8 * bytes;
    const std::uint32_t stuff = (dynamic_span - 1) / 4, stuff_in_head = (kArbitrationHead - 1) / 4;
    b.nominal += stuff_in_head;
    b.data += stuff - stuff_in_head;
  }
  return b;
}

BusMonitor::BusMonitor(const std::string& iface, bool can_fd)
    : link_(link::SocketCanOptions{.interface = iface, .receive_error_frames = false,
                                   .receive_buffer_bytes = 8 << 20, .fd = can_fd}),
      thread_([this] {
        pin_this_thread(kAnswererCpu);
        run();
      }) {}

BusMonitor::~BusMonitor() {
  stop_ = true;
  thread_.join();
}

void BusMonitor::run() {
  link::CanFrame f;
  while (!stop_.load()) {
    if (!link_.receive(f)) {
      dropped_.store(link_.counters().dropped_by_kernel);
      idle_rounds_.fetch_add(1);
      link_.wait_readable(20);
      continue;
    }
    if (f.id >= ignore_lo_.load() && f.id <= ignore_hi_.load()) continue;
    payload_.fetch_add(f.len);
    frames_.fetch_add(1);
    for (const bool worst : {false, true}) {
      const FrameBits b = f.fd ? canfd_frame_bits(f.len, worst) : classic_frame_bits(f.len, worst);
      // A CAN FD frame without bit-rate switch sends its data phase at the nominal rate.
      const bool switched = f.fd && (f.fd_flags & link::kFdBrs);
      nominal_bits_[worst].fetch_add(switched ? b.nominal : b.nominal + b.data);
      data_bits_[worst].fetch_add(switched ? b.data : 0);
    }
  }
}

void BusMonitor::drain() {
  // Two idle rounds after the call: the socket was empty at least once since.
  const std::uint64_t start = idle_rounds_.load();
  while (idle_rounds_.load() < start + 2) std::this_thread::sleep_for(std::chrono::milliseconds(5));
}

void BusMonitor::reset() {
  drain();
  base_frames_ = frames_.load();
  base_payload_ = payload_.load();
  base_dropped_ = dropped_.load();
  for (int w = 0; w < 2; ++w) {
    base_nominal_bits_[w] = nominal_bits_[w].load();
    base_data_bits_[w] = data_bits_[w].load();
  }
}

BusMonitor::RateBits BusMonitor::rate_bits(bool worst) const {
  return {nominal_bits_[worst].load() - base_nominal_bits_[worst], data_bits_[worst].load() - base_data_bits_[worst]};
}

void pin_this_thread(unsigned cpu) {
  if (std::thread::hardware_concurrency() <= cpu) return;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  (void)pthread_setaffinity_np(pthread_self(), sizeof set, &set);  // a refusal leaves it unpinned
}

std::vector<double> raw_ping_pong_us(const std::string& iface, const std::string& peer_iface, int iterations,
                                     std::uint32_t ping_id, std::uint32_t pong_id, int warmup,
                                     const std::function<void()>& after_warmup) {
  using link::CanFrame;
  using link::SendResult;
  link::SocketCanTransport pinger(
      link::SocketCanOptions{.interface = iface, .filters = {{pong_id, 0x7FF, false}}});
  link::SocketCanTransport ponger(
      link::SocketCanOptions{.interface = peer_iface, .filters = {{ping_id, 0x7FF, false}}});
  std::atomic<bool> stop{false};
  std::thread echo([&] {
    pin_this_thread(kAnswererCpu);
    CanFrame f;
    while (!stop.load(std::memory_order_relaxed)) {
      if (!ponger.wait_readable(100)) continue;
      while (ponger.receive(f)) {
        f.id = pong_id;
        while (ponger.send(f) == SendResult::WouldBlock) std::this_thread::yield();
      }
    }
  });
  std::vector<double> rtt;
  rtt.reserve(static_cast<std::size_t>(iterations));
  CanFrame ping;
  ping.id = ping_id;
  ping.len = 8;
  for (int i = -warmup; i < iterations; ++i) {
    if (i == 0 && after_warmup) after_warmup();
    std::memcpy(ping.data.data(), &i, sizeof i);
    const double t0 = now_s();
    while (pinger.send(ping) == SendResult::WouldBlock) std::this_thread::yield();
    CanFrame pong;
    bool got = false;
    while (!got) {
      if (!pinger.wait_readable(5000)) break;
      while (pinger.receive(pong)) {
        int echoed = 0;
        std::memcpy(&echoed, pong.data.data(), sizeof echoed);
        if (echoed == i) got = true;
      }
    }
    if (!got) break;  // lost pong on a bus without loss: stop rather than skew the numbers
    if (i >= 0) rtt.push_back((now_s() - t0) * 1e6);
  }
  stop = true;
  echo.join();
  return rtt;
}

namespace {

class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }

 private:
  int fd_;
};

int open_isotp(const std::string& iface, std::uint32_t tx_id, std::uint32_t rx_id,
               bool txtime_zero, bool can_fd) {
  const int fd = ::socket(PF_CAN, SOCK_DGRAM | SOCK_CLOEXEC, CAN_ISOTP);
  if (fd < 0) {
    throw std::runtime_error("isotp: socket(PF_CAN, SOCK_DGRAM, CAN_ISOTP): " +
                             std::string(std::strerror(errno)) + " (load can-isotp)");
  }
  can_isotp_options opts{};
  opts.frame_txtime = txtime_zero ? CAN_ISOTP_FRAME_TXTIME_ZERO : CAN_ISOTP_DEFAULT_FRAME_TXTIME;
  opts.txpad_content = CAN_ISOTP_DEFAULT_PAD_CONTENT;
  opts.rxpad_content = CAN_ISOTP_DEFAULT_PAD_CONTENT;
  if (::setsockopt(fd, SOL_CAN_ISOTP, CAN_ISOTP_OPTS, &opts, sizeof opts) != 0) {
    const int err = errno;
    ::close(fd);
    throw std::runtime_error("isotp: CAN_ISOTP_OPTS: " + std::string(std::strerror(err)));
  }
  if (can_fd) {  // CAN FD link layer: 64-byte frames with bit-rate switch
    can_isotp_ll_options ll{};
    ll.mtu = CANFD_MTU;
    ll.tx_dl = 64;
    ll.tx_flags = CANFD_BRS;
    if (::setsockopt(fd, SOL_CAN_ISOTP, CAN_ISOTP_LL_OPTS, &ll, sizeof ll) != 0) {
      const int err = errno;
      ::close(fd);
      throw std::runtime_error("isotp: CAN_ISOTP_LL_OPTS (mtu 72, tx_dl 64): " + std::string(std::strerror(err)));
    }
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(::if_nametoindex(iface.c_str()));
  addr.can_addr.tp.tx_id = tx_id;
  addr.can_addr.tp.rx_id = rx_id;
  if (addr.can_ifindex == 0 ||
      ::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int err = errno;
    ::close(fd);
    throw std::runtime_error("isotp: bind " + iface + ": " + std::strerror(err));
  }
  return fd;
}

}  // namespace

std::vector<double> isotp_transfer_s(const std::string& iface, const std::string& peer_iface, std::size_t size,
                                     int rounds,
                                     bool txtime_zero, std::uint32_t tx_id,
                                     std::uint32_t rx_id, bool can_fd) {
  Fd tx(open_isotp(iface, tx_id, rx_id, txtime_zero, can_fd));
  Fd rx(open_isotp(peer_iface, rx_id, tx_id, txtime_zero, can_fd));
  std::vector<std::uint8_t> msg(size), got(size + 16);
  for (std::size_t i = 0; i < size; ++i) msg[i] = static_cast<std::uint8_t>(i * 7 + 1);
  std::vector<double> out;
  for (int r = 0; r < rounds; ++r) {
    msg[0] = static_cast<std::uint8_t>(r);
    const double t0 = now_s();
    // write() returns once the kernel took the PDU; the FF/FC/CF exchange runs in-kernel.
    if (::write(tx.get(), msg.data(), msg.size()) != static_cast<ssize_t>(msg.size())) {
      throw std::runtime_error("isotp: write: " + std::string(std::strerror(errno)));
    }
    pollfd p{rx.get(), POLLIN, 0};
    if (::poll(&p, 1, 20000) != 1) throw std::runtime_error("isotp: no PDU within 20 s");
    const ssize_t n = ::read(rx.get(), got.data(), got.size());
    const double t1 = now_s();
    if (n != static_cast<ssize_t>(size) || std::memcmp(got.data(), msg.data(), size) != 0) {
      throw std::runtime_error("isotp: received PDU differs from the one sent");
    }
    out.push_back(t1 - t0);
  }
  return out;
}

}  // namespace rig::bench
