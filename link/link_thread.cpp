#include "link/link_thread.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>

#include "link/endpoint_loop.hpp"

namespace rig::link {

LinkThread::LinkThread(const std::string& interface, Role role, std::uint8_t node,
                       const std::optional<HostAuth>& auth, bool fd)
    : queue_listener_(*this), host_(interface, role, node, queue_listener_, auth, fd),
      wake_fd_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {}

LinkThread::~LinkThread() {
  stop_ = true;
  wake();
  if (thread_.joinable()) thread_.join();
  if (wake_fd_ >= 0) ::close(wake_fd_);
}

void LinkThread::start() {
  if (!thread_.joinable()) thread_ = std::thread([this] { run(); });
}

void LinkThread::wake() {
  if (wake_fd_ < 0) return;
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(wake_fd_, &one, sizeof one);  // full: already awake
}

// The link thread: wait for a frame, a wake-up or the endpoint's next deadline without the
// lock; then one step of the loop (read what arrived, run the timers) under it.
void LinkThread::run() {
  while (!stop_) {
    std::uint64_t wait_us;
    {
      std::lock_guard lock(endpoint_mutex_);
      const std::uint64_t now = monotonic_now_us();
      const std::uint64_t deadline = host_.endpoint().next_deadline_us(now);
      wait_us = std::min<std::uint64_t>(deadline > now ? deadline - now : 0, EndpointLoop::kMaxStep_us);
    }
    pollfd fds[2] = {{host_.fd(), POLLIN, 0}, {wake_fd_, POLLIN, 0}};
    const int wait_ms = static_cast<int>((wait_us + 999) / 1000);  // as EndpointLoop::step
    if (::poll(fds, wake_fd_ >= 0 ? 2 : 1, wait_ms) > 0 && (fds[1].revents & POLLIN)) {
      std::uint64_t n;
      [[maybe_unused]] const ssize_t r = ::read(wake_fd_, &n, sizeof n);
    }
    std::lock_guard lock(endpoint_mutex_);
    host_.loop().step(0);
  }
}

void LinkThread::push(Delivery d) {
  {
    std::lock_guard lock(queue_mutex_);
    queue_.push_back(std::move(d));
    if (queue_.size() > queued_max_) queued_max_ = queue_.size();
  }
  queued_.notify_one();
}

void LinkThread::Queue::on_message(const AppMessage& m) {
  Delivery d;
  d.kind = Delivery::Kind::Message;
  d.message = m;
  owner_.push(std::move(d));
}

void LinkThread::Queue::on_large_message(LargeKind k, std::span<const std::uint8_t> b) {
  Delivery d;
  d.kind = Delivery::Kind::Large;
  d.large_kind = k;
  d.bytes.assign(b.begin(), b.end());
  owner_.push(std::move(d));
}

void LinkThread::Queue::on_link_event(const LinkEvent& e) {
  Delivery d;
  d.kind = Delivery::Kind::Event;
  d.event = e;
  owner_.push(std::move(d));
}

bool LinkThread::Queue::ready_for_message() const {
  std::lock_guard lock(owner_.queue_mutex_);
  return owner_.queue_.size() < kMaxQueued;
}

std::size_t LinkThread::deliver(LinkListener& listener, std::uint64_t max_wait_us) {
  std::deque<Delivery> taken;
  {
    std::unique_lock lock(queue_mutex_);
    queued_.wait_for(lock, std::chrono::microseconds(max_wait_us), [this] { return !queue_.empty(); });
    taken.swap(queue_);
  }
  if (taken.size() >= kMaxQueued) wake();  // the endpoint may hold a frame for room
  for (const Delivery& d : taken) {
    switch (d.kind) {
      case Delivery::Kind::Message: listener.on_message(d.message); break;
      case Delivery::Kind::Large: listener.on_large_message(d.large_kind, d.bytes); break;
      case Delivery::Kind::Event: listener.on_link_event(d.event); break;
    }
  }
  return taken.size();
}

void LinkThread::deliver_for(LinkListener& listener, std::uint64_t duration_us) {
  for (const std::uint64_t end = monotonic_now_us() + duration_us;;) {
    const std::uint64_t now = monotonic_now_us();
    if (now >= end) return;
    deliver(listener, end - now);
  }
}

SendStatus LinkThread::send(const AppMessage& m, std::uint64_t now_us) {
  SendStatus s;
  {
    std::lock_guard lock(endpoint_mutex_);
    s = host_.endpoint().send(m, now_us);
  }
  wake();
  return s;
}

SendStatus LinkThread::send_large(LargeKind kind, std::span<const std::uint8_t> bytes, std::uint64_t now_us) {
  SendStatus s;
  {
    std::lock_guard lock(endpoint_mutex_);
    s = host_.endpoint().send_large(kind, bytes, now_us);
  }
  wake();
  return s;
}

LinkState LinkThread::state() const {
  std::lock_guard lock(endpoint_mutex_);
  return host_.endpoint().state();
}

bool LinkThread::large_in_progress() const {
  std::lock_guard lock(endpoint_mutex_);
  return host_.endpoint().large_in_progress();
}

SessionSnapshot LinkThread::snapshot() const {
  std::lock_guard lock(endpoint_mutex_);
  return host_.endpoint().snapshot();
}

SocketCanCounters LinkThread::transport_counters() const {
  std::lock_guard lock(endpoint_mutex_);
  return host_.transport_counters();
}

}  // namespace rig::link
