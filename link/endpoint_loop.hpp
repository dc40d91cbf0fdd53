// EndpointLoop: drives up to kMaxEndpoints LinkEndpoints from one thread over real
// transports — waits in poll() on the transports' fds until a frame arrives or the
// earliest endpoint deadline, feeds received frames to on_frame(), calls poll(now) on
// time. The session itself has no clock and no I/O (session.hpp); this is the glue the
// hosts, tools and `can` tests share.
//
// Time: CLOCK_MONOTONIC [us]. A transport whose fd() is -1 is polled by receive() every
// kIdlePoll_us at most.
// Memory: fixed arrays; step() and run_until() never allocate (link/tests/endpoint_loop_test
// counts operator new). One thread owns the loop and every endpoint in it.
#pragma once

#include <array>
#include <cstdint>
#include <functional>

#include "link/can_frame.hpp"
#include "link/session.hpp"

namespace rig::link {

std::uint64_t monotonic_now_us();  // CLOCK_MONOTONIC [us]

class EndpointLoop {
 public:
  static constexpr std::size_t kMaxEndpoints = 4;
  static constexpr std::uint64_t kIdlePoll_us = 1'000;  // [us] for fd-less transports
  static constexpr std::uint64_t kMaxStep_us = 50'000;  // [us] run_until re-checks done()

  // false when full. The endpoint must use `transport` (the loop reads, it never sends).
  bool add(LinkEndpoint& endpoint, FrameTransport& transport);

  // One round: waits at most max_wait_us (less when a deadline is due), then handles what
  // arrived and calls poll() on every endpoint. Returns the frames handled.
  std::size_t step(std::uint64_t max_wait_us);

  // Steps until done() returns true (checked before every step) or timeout_us passes.
  // Returns done()'s last value. done may send on the endpoints. No allocation.
  template <class Done>
  bool run_until(Done&& done, std::uint64_t timeout_us) {
    const std::uint64_t end = monotonic_now_us() + timeout_us;
    for (;;) {
      if (done()) return true;
      const std::uint64_t now = monotonic_now_us();
      if (now >= end) return done();
      step(end - now < kMaxStep_us ? end - now : kMaxStep_us);
    }
  }
  void run_for(std::uint64_t duration_us) {
    run_until([] { return false; }, duration_us);
  }

  // Called for every frame received, before the endpoint sees it (tools print them).
  // Setting it may allocate; calling it does not (unless the hook does).
  void set_frame_hook(std::function<void(std::size_t endpoint_index, const CanFrame&)> hook) {
    hook_ = std::move(hook);
  }

 private:
  struct Entry {
    LinkEndpoint* endpoint = nullptr;
    FrameTransport* transport = nullptr;
  };
  std::array<Entry, kMaxEndpoints> entries_{};
  std::size_t count_ = 0;
  std::function<void(std::size_t, const CanFrame&)> hook_;
};

}  // namespace rig::link
