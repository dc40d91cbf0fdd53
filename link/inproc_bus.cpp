#include "link/inproc_bus.hpp"

#include <algorithm>

namespace rig::link {

class InprocBus::Port final : public FrameTransport {
 public:
  explicit Port(InprocBus& bus) : bus_(bus) {}
  SendResult send(const CanFrame& frame) override {
    if (bus_.chance(bus_.faults_.would_block)) {
      ++bus_.counters_.would_block;
      return SendResult::WouldBlock;
    }
    bus_.on_send(this, frame);
    return SendResult::Sent;
  }
  bool receive(CanFrame& out) override {
    if (queue_.empty()) return false;
    out = queue_.front();
    queue_.pop_front();
    return true;
  }
  std::deque<CanFrame> queue_;

 private:
  InprocBus& bus_;
};

InprocBus::InprocBus(std::uint64_t seed, const BusFaults& faults, std::size_t rx_queue_capacity)
    : rng_(seed), faults_(faults), rx_capacity_(rx_queue_capacity) {}

InprocBus::~InprocBus() = default;

FrameTransport& InprocBus::add_port() {
  ports_.push_back(std::make_unique<Port>(*this));
  return *ports_.back();
}

bool InprocBus::chance(double p) {
  if (p <= 0.0) return false;
  // Top 53 bits -> [0, 1): mt19937_64's output is fixed by the standard, so runs reproduce
  // across standard libraries (std::uniform_real_distribution would not).
  const double u = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
  return u < p;
}

std::uint64_t InprocBus::below(std::uint64_t n) { return n == 0 ? 0 : rng_() % n; }

void InprocBus::partition(std::uint64_t from_us, std::uint64_t until_us) {
  partitions_.emplace_back(from_us, until_us);
}

void InprocBus::advance_to(std::uint64_t now_us) {
  now_us_ = std::max(now_us_, now_us);
  for (auto it = held_.begin(); it != held_.end();) {
    if (it->release_us <= now_us_) {
      const Held h = *it;
      it = held_.erase(it);
      deliver(h.from, h.frame);
    } else {
      ++it;
    }
  }
}

void InprocBus::inject(const CanFrame& f, const FrameTransport* from) {
  deliver(static_cast<const Port*>(from), f);
}

void InprocBus::tick_held() {
  for (auto it = held_.begin(); it != held_.end();) {
    if (--it->frames_left == 0) {
      const Held h = *it;
      it = held_.erase(it);
      deliver(h.from, h.frame);
    } else {
      ++it;
    }
  }
}

void InprocBus::on_send(const Port* from, const CanFrame& sent) {
  ++counters_.sent;
  for (const auto& [a, b] : partitions_) {
    if (now_us_ >= a && now_us_ < b) {
      ++counters_.partitioned;
      return;
    }
  }
  // Every fault draw happens for every frame, in a fixed order, so one seed gives one run.
  const bool drop = chance(faults_.drop);
  const bool corrupt = chance(faults_.corrupt);
  const bool duplicate = chance(faults_.duplicate);
  const bool reorder = chance(faults_.reorder);
  // Frames already held back count this frame as one that overtook them.
  tick_held();
  if (drop) {
    ++counters_.dropped;
    return;
  }
  CanFrame f = sent;
  f.timestamp_us = now_us_;
  if (corrupt) {
    ++counters_.corrupted;
    const std::uint64_t bits = 11 + 8ull * f.len;
    const int flips = 1 + static_cast<int>(below(3));
    std::uint64_t chosen[3] = {bits, bits, bits};
    for (int i = 0; i < flips; ++i) {
      std::uint64_t b;
      do b = below(bits); while (std::find(chosen, chosen + i, b) != chosen + i);
      chosen[i] = b;
      if (b < 11) f.id ^= 1u << b;
      else f.data[(b - 11) / 8] ^= static_cast<std::uint8_t>(1u << ((b - 11) % 8));
    }
  }
  const int copies = duplicate ? 2 : 1;
  if (duplicate) ++counters_.duplicated;
  for (int c = 0; c < copies; ++c) {
    // A duplicate's second copy may be held back on its own; the first goes by `reorder`.
    const bool hold = c == 0 ? reorder : chance(faults_.reorder);
    if (hold) {
      ++counters_.reordered;
      const auto n = 1 + static_cast<std::uint32_t>(below(std::max<std::uint32_t>(1, faults_.reorder_max_frames)));
      held_.push_back({f, from, n, now_us_ + faults_.hold_max_us});
    } else {
      deliver(from, f);
    }
  }
}

void InprocBus::deliver(const Port* from, const CanFrame& f) {
  for (auto& p : ports_) {
    if (p.get() == from) continue;
    if (p->queue_.size() >= rx_capacity_) {
      ++counters_.rx_overflow;
      continue;
    }
    ++counters_.delivered;
    p->queue_.push_back(f);
  }
}

}  // namespace rig::link
