#include "link/endpoint_loop.hpp"

#include <poll.h>
#include <time.h>

#include <algorithm>
#include <cerrno>

namespace rig::link {

std::uint64_t monotonic_now_us() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000u +
         static_cast<std::uint64_t>(ts.tv_nsec) / 1'000u;
}

bool EndpointLoop::add(LinkEndpoint& endpoint, FrameTransport& transport) {
  if (count_ == kMaxEndpoints) return false;
  entries_[count_++] = Entry{&endpoint, &transport};
  return true;
}

std::size_t EndpointLoop::step(std::uint64_t max_wait_us) {
  std::uint64_t now = monotonic_now_us();
  std::uint64_t wait_us = max_wait_us;
  std::array<pollfd, kMaxEndpoints> fds{};
  nfds_t nfds = 0;
  for (std::size_t i = 0; i < count_; ++i) {
    const std::uint64_t deadline = entries_[i].endpoint->next_deadline_us(now);
    wait_us = std::min(wait_us, deadline > now ? deadline - now : 0);
    const int fd = entries_[i].transport->fd();
    if (fd >= 0) {
      fds[nfds++] = pollfd{fd, POLLIN, 0};
    } else {
      wait_us = std::min(wait_us, kIdlePoll_us);
    }
  }
  // Round up so a deadline 0.4 ms away does not turn into a busy spin of 0 ms waits.
  const int wait_ms = static_cast<int>((wait_us + 999) / 1000);
  if (nfds > 0) {
    while (::poll(fds.data(), nfds, wait_ms) < 0 && errno == EINTR) {
    }
  } else if (wait_ms > 0) {
    const timespec ts{static_cast<time_t>(wait_us / 1'000'000),
                      static_cast<long>(wait_us % 1'000'000) * 1000};
    ::nanosleep(&ts, nullptr);
  }

  // One clock read for what arrived and the timers after it: in a VM the clock is an HPET
  // read (2.8 us each under QEMU TCG, 11 % of a round-trip benchmark's CPU samples), and
  // the frames of one wake-up arrived together.
  now = monotonic_now_us();
  std::size_t handled = 0;
  CanFrame f;
  for (std::size_t i = 0; i < count_; ++i) {
    // Bounded per round so one flooded transport cannot starve the others' timers.
    for (int n = 0; n < 256 && entries_[i].transport->receive(f); ++n) {
      if (hook_) hook_(i, f);
      entries_[i].endpoint->on_frame(f, now);
      ++handled;
    }
  }
  for (std::size_t i = 0; i < count_; ++i) entries_[i].endpoint->poll(now);
  return handled;
}

}  // namespace rig::link
