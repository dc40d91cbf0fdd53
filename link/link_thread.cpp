#include "link/link_thread.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>

#include "link/endpoint_loop.hpp"

namespace rig::link {

// A slot's endpoint listener: queues on the link thread (which holds the lock).
class LinkThread::QueueListener final : public LinkListener {
 public:
  QueueListener(LinkThread& owner, std::size_t slot) : owner_(owner), slot_(slot) {}
  void on_message(const AppMessage& m) override {
    Delivery d;
    d.kind = Delivery::Kind::Message;
    d.message = m;
    push(std::move(d));
  }
  void on_large_message(LargeKind k, std::span<const std::uint8_t> b) override {
    Delivery d;
    d.kind = Delivery::Kind::Large;
    d.large_kind = k;
    d.bytes.assign(b.begin(), b.end());
    push(std::move(d));
  }
  void on_link_event(const LinkEvent& e) override {
    Delivery d;
    d.kind = Delivery::Kind::Event;
    d.event = e;
    push(std::move(d));
  }
  bool ready_for_message() const override { return owner_.has_room(slot_); }

 private:
  void push(Delivery d) {
    d.slot = slot_;
    owner_.push(std::move(d));
  }
  LinkThread& owner_;
  std::size_t slot_;
};

// A bound endpoint seen from the owner's thread.
class LinkThread::LockedSession final : public Session {
 public:
  explicit LockedSession(LinkThread& owner) : owner_(owner) {}
  void bind(LinkEndpoint& e) { endpoint_ = &e; }
  SendStatus send(const AppMessage& m, std::uint64_t now_us) override {
    const SendStatus s = owner_.locked([&] { return endpoint_->send(m, now_us); });
    owner_.wake();
    return s;
  }
  SendStatus send_large(LargeKind kind, std::span<const std::uint8_t> bytes, std::uint64_t now_us) override {
    const SendStatus s = owner_.locked([&] { return endpoint_->send_large(kind, bytes, now_us); });
    owner_.wake();
    return s;
  }
  LinkState state() const override {
    return owner_.locked([&] { return endpoint_->state(); });
  }
  bool large_in_progress() const override {
    return owner_.locked([&] { return endpoint_->large_in_progress(); });
  }
  SessionSnapshot snapshot() const override {
    return owner_.locked([&] { return endpoint_->snapshot(); });
  }

 private:
  LinkThread& owner_;
  LinkEndpoint* endpoint_ = nullptr;
};

LinkThread::LinkThread() : wake_fd_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {
  for (std::size_t i = 0; i < kSlots; ++i) {
    slots_[i].queue_listener = std::make_unique<QueueListener>(*this, i);
    slots_[i].session = std::make_unique<LockedSession>(*this);
  }
}

LinkThread::~LinkThread() {
  stop();
  if (wake_fd_ >= 0) ::close(wake_fd_);
}

LinkListener& LinkThread::queueing_listener(std::size_t slot) { return *slots_.at(slot).queue_listener; }
Session& LinkThread::session(std::size_t slot) { return *slots_.at(slot).session; }
const Session& LinkThread::session(std::size_t slot) const { return *slots_.at(slot).session; }

void LinkThread::bind(std::size_t slot, LinkEndpoint& endpoint, LinkListener& owner) {
  slots_.at(slot).session->bind(endpoint);
  slots_.at(slot).owner = &owner;
}

void LinkThread::start(LinkDriver& driver) {
  if (!thread_.joinable()) thread_ = std::thread([this, &driver] { run(driver); });
}

void LinkThread::stop() {
  stop_ = true;
  wake();
  if (thread_.joinable()) thread_.join();
}

void LinkThread::wake() {
  if (wake_fd_ < 0) return;
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(wake_fd_, &one, sizeof one);  // full: already awake
}

// The link thread: wait for a frame, a wake-up or the next deadline without the lock; then
// one step (read what arrived, run the timers) under it.
void LinkThread::run(LinkDriver& driver) {
  while (!stop_) {
    const std::uint64_t wait_us = locked([&] {
      const std::uint64_t now = monotonic_now_us();
      const std::uint64_t deadline = driver.next_deadline_us(now);
      return std::min<std::uint64_t>(deadline > now ? deadline - now : 0, EndpointLoop::kMaxStep_us);
    });
    pollfd fds[2] = {{driver.fd(), POLLIN, 0}, {wake_fd_, POLLIN, 0}};
    const int wait_ms = static_cast<int>((wait_us + 999) / 1000);  // as EndpointLoop::step
    if (::poll(fds, wake_fd_ >= 0 ? 2 : 1, wait_ms) > 0 && (fds[1].revents & POLLIN)) {
      std::uint64_t n;
      [[maybe_unused]] const ssize_t r = ::read(wake_fd_, &n, sizeof n);
    }
    locked([&] { driver.step_now(); });
  }
}

void LinkThread::push(Delivery d) {
  {
    std::lock_guard lock(queue_mutex_);
    const std::size_t queued = ++slots_[d.slot].queued;
    if (queued > queued_max_) queued_max_ = queued;
    queue_.push_back(std::move(d));
  }
  queued_cv_.notify_one();
}

bool LinkThread::has_room(std::size_t slot) const {
  std::lock_guard lock(queue_mutex_);
  return slots_[slot].queued < kMaxQueued;
}

std::size_t LinkThread::deliver(std::uint64_t max_wait_us) {
  std::deque<Delivery> taken;
  bool was_full = false;
  {
    std::unique_lock lock(queue_mutex_);
    queued_cv_.wait_for(lock, std::chrono::microseconds(max_wait_us), [this] { return !queue_.empty(); });
    taken.swap(queue_);
    for (Slot& s : slots_) {
      was_full = was_full || s.queued >= kMaxQueued;
      s.queued = 0;
    }
  }
  if (was_full) wake();  // an endpoint may hold a frame until there is room
  for (const Delivery& d : taken) {
    LinkListener* owner = slots_[d.slot].owner;
    if (!owner) continue;  // a slot never bound has no endpoint to deliver from
    switch (d.kind) {
      case Delivery::Kind::Message: owner->on_message(d.message); break;
      case Delivery::Kind::Large: owner->on_large_message(d.large_kind, d.bytes); break;
      case Delivery::Kind::Event: owner->on_link_event(d.event); break;
    }
  }
  return taken.size();
}

void LinkThread::deliver_for(std::uint64_t duration_us) {
  for (const std::uint64_t end = monotonic_now_us() + duration_us;;) {
    const std::uint64_t now = monotonic_now_us();
    if (now >= end) return;
    deliver(end - now);
  }
}

ThreadedHostLink::ThreadedHostLink(const std::string& interface, Role role, std::uint8_t node, LinkListener& owner,
                                   const std::optional<HostAuth>& auth, bool fd)
    : host_(interface, role, node, thread_.queueing_listener(kSlot), auth, fd) {
  thread_.bind(kSlot, host_.endpoint(), owner);
}

std::string ThreadedFleetLink::add_node(std::uint8_t node, LinkListener& owner, LinkConfig config) {
  if (node >= LinkThread::kSlots) return "FleetLink: node must be 1..15, not " + std::to_string(node);
  std::string err = link_.add_node(node, thread_.queueing_listener(node), config);
  if (!err.empty()) return err;
  thread_.bind(node, *link_.endpoint(node), owner);
  bound_[node] = true;
  return "";
}

Session* ThreadedFleetLink::session(std::uint8_t node) {
  return node < LinkThread::kSlots && bound_[node] ? &thread_.session(node) : nullptr;
}

const Session* ThreadedFleetLink::session(std::uint8_t node) const {
  return node < LinkThread::kSlots && bound_[node] ? &thread_.session(node) : nullptr;
}

}  // namespace rig::link
