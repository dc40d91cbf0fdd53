// inproc_bus: an in-process CAN bus for UNIT TESTS ONLY (the rig runs on real SocketCAN).
//
// Ports implement FrameTransport. A frame sent on one port is delivered to every other
// port (broadcast, no echo to the sender), like CAN. Faults are drawn from a seeded
// std::mt19937_64 in a fixed order, so a seed reproduces a run exactly:
//   drop       the frame is lost for everyone
//   corrupt    1..3 distinct bits flipped among the 11 id bits and the data bits (what
//              virtual CAN lets through: it has no bus CRC)
//   duplicate  the frame arrives twice
//   reorder    the frame is held back and released after 1..reorder_max_frames later frames
//              (or at hold_max_us), so later frames overtake it. Bounded, as frames on a
//              real bus are never held for long.
//   partition  between two times every frame is lost (both directions)
//   would_block send() answers WouldBlock and takes nothing (ENOBUFS)
// Time: the owner calls advance_to(now_us) (fake clock); frames carry it as timestamp_us.
// Memory: per-port receive queues are bounded (rx_queue_capacity); overflow drops (counted),
// as a full socket receive buffer does. Allocation is allowed here (tests only).
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <random>
#include <vector>

#include "link/can_frame.hpp"

namespace rig::link {

struct BusFaults {
  double drop = 0.0;         // probabilities per sent frame, 0..1
  double corrupt = 0.0;
  double duplicate = 0.0;
  double reorder = 0.0;
  double would_block = 0.0;
  std::uint32_t reorder_max_frames = 4;
  std::uint64_t hold_max_us = 5'000;  // [us]
};

struct BusCounters {
  std::uint64_t sent = 0, dropped = 0, corrupted = 0, duplicated = 0, reordered = 0,
                would_block = 0, partitioned = 0, rx_overflow = 0, delivered = 0;
};

class InprocBus {
 public:
  InprocBus(std::uint64_t seed, const BusFaults& faults, std::size_t rx_queue_capacity = 1024);
  ~InprocBus();
  InprocBus(const InprocBus&) = delete;
  InprocBus& operator=(const InprocBus&) = delete;

  // A new port; the reference stays valid for the bus's lifetime.
  FrameTransport& add_port();
  void advance_to(std::uint64_t now_us);  // releases held frames whose time has come
  // Every frame sent in [from_us, until_us) is lost.
  void partition(std::uint64_t from_us, std::uint64_t until_us);
  void set_faults(const BusFaults& f) { faults_ = f; }
  // Puts a frame on the bus as if a port sent it (no faults): for injecting bad input.
  void inject(const CanFrame& f, const FrameTransport* from = nullptr);
  const BusCounters& counters() const { return counters_; }
  std::uint64_t now_us() const { return now_us_; }

 private:
  class Port;
  struct Held {
    CanFrame frame;
    const Port* from;
    std::uint32_t frames_left;
    std::uint64_t release_us;
  };
  friend class Port;
  bool chance(double p);
  std::uint64_t below(std::uint64_t n);  // uniform in [0, n)
  void on_send(const Port* from, const CanFrame& f);
  void deliver(const Port* from, const CanFrame& f);
  void tick_held();

  std::mt19937_64 rng_;
  BusFaults faults_;
  std::size_t rx_capacity_;
  std::vector<std::unique_ptr<Port>> ports_;
  std::deque<Held> held_;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> partitions_;
  std::uint64_t now_us_ = 0;
  BusCounters counters_;
};

}  // namespace rig::link
