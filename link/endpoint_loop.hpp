// EndpointLoop: drives up to kMaxEndpoints LinkEndpoints from one thread over real
// transports — waits in poll() on the transports' fds until a frame arrives or the
// earliest endpoint deadline, feeds received frames to on_frame(), calls poll(now) on
// time. The session itself has no clock and no I/O (session.hpp); this is the glue the
// hosts, tools and `can` tests share.
//
// Time: CLOCK_MONOTONIC [us]. A transport whose fd() is -1 is polled by receive() every
// kIdlePoll_us at most.
// Memory: fixed arrays; no allocation. One thread owns the loop and every endpoint in it.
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

  // false when full. The endpoint must use `transport` (the loop reads, it never sends).
  bool add(LinkEndpoint& endpoint, FrameTransport& transport);

  // One round: waits at most max_wait_us (less when a deadline is due), then handles what
  // arrived and calls poll() on every endpoint. Returns the frames handled.
  std::size_t step(std::uint64_t max_wait_us);

  // Steps until done() returns true (checked after every step) or timeout_us passes.
  // Returns done()'s last value. done may send on the endpoints.
  bool run_until(const std::function<bool()>& done, std::uint64_t timeout_us);
  void run_for(std::uint64_t duration_us);

  // Called for every frame received, before the endpoint sees it (tools print them).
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
