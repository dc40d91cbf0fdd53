// LinkThread: the planning host's sessions on a thread of their own, so that they hear,
// acknowledge, heartbeat and retransmit while the planner works. The planner searches
// plans and writes its journal on what it is handed (130-480 ms a failure report in the
// loaded VM, more for a fleet's re-plan); with the sessions on that thread, the control
// hosts' next requests sat unread meanwhile, their RTO fired and they repeated frames the
// planner had in its socket (issue 12: spurious retransmissions in a fault-free run).
// The planner's thread still does all the planning; only the sessions move.
//
// Threads and ownership:
//   - the link thread owns what it drives (a HostLink, or a FleetLink and its transport:
//     LinkDriver): it alone calls on_frame() and poll(), waiting in poll(2) on the CAN
//     socket and an eventfd without the lock, and stepping under it;
//   - each session's endpoint is given queueing_listener(slot) as its listener: what it
//     delivers (AppMessages, large messages, link events) is queued in arrival order and
//     handed to that slot's owner listener by deliver(), on the owner's thread, outside
//     the lock. The owner listener may take as long as it likes and may call session(slot)
//     (a Session whose calls take the lock for the call only);
//   - each slot's queue is bounded (kMaxQueued): when full, ready_for_message() says no
//     and the endpoint holds the next frame unacknowledged, as any listener's
//     back-pressure (session.hpp): the peer's window fills, nothing is lost.
// Memory: the queues, at most kMaxQueued entries a slot, a large message copied into its
// entry (planning host only: it allocates; the control host never uses this).
#pragma once

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "link/fleet_link.hpp"
#include "link/host_link.hpp"
#include "link/session.hpp"

namespace rig::link {

// What a link thread drives: called with the thread's lock held, never waits.
class LinkDriver {
 public:
  virtual int fd() const = 0;  // the socket to wait on (POLLIN)
  virtual std::uint64_t next_deadline_us(std::uint64_t now_us) const = 0;
  virtual void step_now() = 0;  // reads what arrived, runs the sessions' timers

 protected:
  ~LinkDriver() = default;
};

class LinkThread {
 public:
  static constexpr std::size_t kSlots = 16;      // a node id each (0..15)
  static constexpr std::size_t kMaxQueued = 64;  // deliveries a slot may hold for its owner

  LinkThread();
  ~LinkThread();  // stops and joins the thread
  LinkThread(const LinkThread&) = delete;
  LinkThread& operator=(const LinkThread&) = delete;

  // Before start(). The listener slot's endpoint must be constructed with.
  LinkListener& queueing_listener(std::size_t slot);
  // Before start(): slot's endpoint, and the listener deliver() hands its deliveries to.
  void bind(std::size_t slot, LinkEndpoint& endpoint, LinkListener& owner);
  // The bound endpoint seen from any thread: each call under the lock; sends wake the
  // link thread (its deadlines changed).
  Session& session(std::size_t slot);
  const Session& session(std::size_t slot) const;
  // Starts the link thread on `driver` (once). stop() joins it: call it before the
  // driver or a bound endpoint is destroyed (the destructor calls it too).
  void start(LinkDriver& driver);
  void stop();

  // Owner's thread: waits up to max_wait_us for a delivery, then hands everything queued,
  // in arrival order, to the slots' owners outside the lock. Returns how many were handed.
  std::size_t deliver(std::uint64_t max_wait_us);
  void deliver_for(std::uint64_t duration_us);  // deliver() for that long

  // Runs f() under the lock: to read what the driver holds (counters, a fleet's conflicts).
  template <class F>
  auto locked(F&& f) const {
    std::lock_guard lock(mutex_);
    return f();
  }
  std::size_t deliveries_queued_max() const { return queued_max_.load(); }  // high-water mark of a slot

 private:
  struct Delivery {
    enum class Kind : std::uint8_t { Message, Large, Event } kind = Kind::Message;
    std::size_t slot = 0;
    AppMessage message{};
    LargeKind large_kind{};
    std::vector<std::uint8_t> bytes;
    LinkEvent event{};
  };
  class QueueListener;
  class LockedSession;
  struct Slot {
    std::unique_ptr<QueueListener> queue_listener;
    std::unique_ptr<LockedSession> session;
    LinkListener* owner = nullptr;
    std::size_t queued = 0;  // deliveries of this slot in queue_ (under queue_mutex_)
  };
  void push(Delivery d);
  bool has_room(std::size_t slot) const;
  void run(LinkDriver& driver);
  void wake();

  std::array<Slot, kSlots> slots_;
  mutable std::mutex mutex_;        // guards the driver and every endpoint
  mutable std::mutex queue_mutex_;  // guards queue_ and Slot::queued
  std::condition_variable queued_cv_;
  std::deque<Delivery> queue_;
  std::atomic<std::size_t> queued_max_{0};
  int wake_fd_ = -1;  // eventfd: a send changed the deadlines, room in a queue, or stop
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// One HostLink (the planning host's `serve`) driven by a LinkThread: as HostLink, with the
// owner's listener fed on the owner's thread by deliver().
class ThreadedHostLink final : LinkDriver {
 public:
  ThreadedHostLink(const std::string& interface, Role role, std::uint8_t node, LinkListener& owner,
                   const std::optional<HostAuth>& auth = std::nullopt, bool fd = false);
  ~ThreadedHostLink() { thread_.stop(); }  // before host_ goes
  ThreadedHostLink(const ThreadedHostLink&) = delete;
  ThreadedHostLink& operator=(const ThreadedHostLink&) = delete;
  bool ok() const { return host_.ok(); }
  std::string error() const { return host_.error(); }
  void start() { thread_.start(*this); }
  std::size_t deliver(std::uint64_t max_wait_us) { return thread_.deliver(max_wait_us); }
  void deliver_for(std::uint64_t duration_us) { thread_.deliver_for(duration_us); }
  Session& session() { return thread_.session(kSlot); }
  std::uint16_t epoch() const { return host_.epoch(); }  // fixed at construction
  SocketCanCounters transport_counters() const {
    return thread_.locked([this] { return host_.transport_counters(); });
  }
  std::size_t deliveries_queued_max() const { return thread_.deliveries_queued_max(); }

 private:
  int fd() const override { return host_.fd(); }
  std::uint64_t next_deadline_us(std::uint64_t now_us) const override {
    return host_.endpoint().next_deadline_us(now_us);
  }
  void step_now() override { host_.loop().step(0); }

  static constexpr std::size_t kSlot = 0;  // the one session
  LinkThread thread_;  // before host_: the endpoint is given its queueing listener
  HostLink host_;
};

// A FleetLink (the planning host's `fleet-serve`: a session per control host on one
// transport) driven by a LinkThread, a slot per node id. Allocate it once (make_unique):
// it holds the FleetLink's fixed slots. `transport` must outlive it.
class ThreadedFleetLink final : public FleetSessions, LinkDriver {
 public:
  explicit ThreadedFleetLink(FrameTransport& transport) : link_(transport) {}
  ~ThreadedFleetLink() { thread_.stop(); }  // before link_ goes
  ThreadedFleetLink(const ThreadedFleetLink&) = delete;
  ThreadedFleetLink& operator=(const ThreadedFleetLink&) = delete;

  // Before start(): as FleetLink::add_node, `owner` fed by deliver() on the owner's thread.
  std::string add_node(std::uint8_t node, LinkListener& owner, LinkConfig config);
  // Before start(); the handler runs on the link thread.
  void set_conflict_handler(std::function<void(std::uint8_t, const std::string&)> h) {
    link_.set_conflict_handler(std::move(h));
  }
  void start() { thread_.start(*this); }
  std::size_t deliver(std::uint64_t max_wait_us) { return thread_.deliver(max_wait_us); }
  void deliver_for(std::uint64_t duration_us) { thread_.deliver_for(duration_us); }

  Session* session(std::uint8_t node);  // nullptr: no session (each call under the lock)
  const Session* session(std::uint8_t node) const override;
  bool in_conflict(std::uint8_t node) const override {
    return thread_.locked([&] { return link_.in_conflict(node); });
  }
  std::size_t deliveries_queued_max() const { return thread_.deliveries_queued_max(); }

 private:
  int fd() const override { return link_.fd(); }
  std::uint64_t next_deadline_us(std::uint64_t now_us) const override { return link_.next_deadline_us(now_us); }
  void step_now() override { link_.step(0); }

  LinkThread thread_;  // before link_: the endpoints are given its queueing listeners
  FleetLink link_;
  std::array<bool, LinkThread::kSlots> bound_{};
};

}  // namespace rig::link
