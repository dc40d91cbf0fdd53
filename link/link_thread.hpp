// LinkThread: a HostLink whose endpoint runs on a thread of its own, so that it hears,
// acknowledges, heartbeats and retransmits while its owner works. The planning host's
// owner thread searches plans and writes its journal on what it is handed (130-480 ms a
// failure report in the loaded VM); with the endpoint on that thread, the control host's
// next request sat unread meanwhile, its RTO fired and it repeated frames the planner had
// in its socket (issue 12: spurious retransmissions in a fault-free run). The planner's
// thread still does all the planning; only the session moves.
//
// Threads and ownership:
//   - the link thread owns the HostLink: it alone calls on_frame() and poll(), waiting in
//     poll(2) on the CAN socket and an eventfd without the lock, and stepping the endpoint
//     under it;
//   - what the endpoint delivers (AppMessages, large messages, link events) is queued in
//     arrival order and handed to the owner's listener by deliver(), on the owner's
//     thread, outside the lock: the listener may take as long as it likes and may call
//     send()/send_large() (Session), which take the lock for the call only;
//   - the queue is bounded (kMaxQueued entries): when full, ready_for_message() says no,
//     and the endpoint holds the next frame unacknowledged, as any listener's back-pressure
//     (session.hpp) — the peer's window then fills and nothing is lost.
// Memory: the HostLink's (fixed) plus the queue, at most kMaxQueued entries, a large message
// copied into its entry (planning host only: it allocates; the control host never uses this).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "link/host_link.hpp"
#include "link/session.hpp"

namespace rig::link {

class LinkThread final : public Session {
 public:
  static constexpr std::size_t kMaxQueued = 64;  // deliveries waiting for the owner

  // As HostLink's constructor; nothing runs until start(). Check ok() / error() first.
  LinkThread(const std::string& interface, Role role, std::uint8_t node,
             const std::optional<HostAuth>& auth = std::nullopt, bool fd = false);
  ~LinkThread();  // stops and joins the thread
  LinkThread(const LinkThread&) = delete;
  LinkThread& operator=(const LinkThread&) = delete;

  bool ok() const { return host_.ok(); }
  std::string error() const { return host_.error(); }
  void start();  // starts the link thread (once)

  // Owner's thread: waits up to max_wait_us for a delivery, then hands everything queued,
  // in arrival order, to `listener` outside the lock. Returns how many were handed.
  std::size_t deliver(LinkListener& listener, std::uint64_t max_wait_us);
  // Owner's thread: deliver() for duration_us (the last Acks before leaving the bus).
  void deliver_for(LinkListener& listener, std::uint64_t duration_us);

  // Session: each call under the lock; sends wake the link thread (the deadlines changed).
  SendStatus send(const AppMessage& m, std::uint64_t now_us) override;
  SendStatus send_large(LargeKind kind, std::span<const std::uint8_t> bytes,
                        std::uint64_t now_us) override;
  LinkState state() const override;
  bool large_in_progress() const override;
  SessionSnapshot snapshot() const override;

  std::uint16_t epoch() const { return host_.epoch(); }  // fixed at construction
  SocketCanCounters transport_counters() const;
  std::uint64_t deliveries_queued_max() const { return queued_max_.load(); }  // high-water mark

 private:
  struct Delivery {
    enum class Kind : std::uint8_t { Message, Large, Event } kind = Kind::Message;
    AppMessage message{};
    LargeKind large_kind{};
    std::vector<std::uint8_t> bytes;
    LinkEvent event{};
  };
  // The endpoint's listener: queues on the link thread (under the endpoint lock).
  class Queue final : public LinkListener {
   public:
    explicit Queue(LinkThread& owner) : owner_(owner) {}
    void on_message(const AppMessage& m) override;
    void on_large_message(LargeKind k, std::span<const std::uint8_t> b) override;
    void on_link_event(const LinkEvent& e) override;
    bool ready_for_message() const override;

   private:
    LinkThread& owner_;
  };
  void push(Delivery d);
  void run();
  void wake();

  Queue queue_listener_;
  HostLink host_;
  mutable std::mutex endpoint_mutex_;  // guards host_ (endpoint, loop, transport)
  mutable std::mutex queue_mutex_;     // guards queue_
  std::condition_variable queued_;
  std::deque<Delivery> queue_;
  std::atomic<std::size_t> queued_max_{0};
  int wake_fd_ = -1;  // eventfd: a send changed the deadlines, room in the queue, or stop
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace rig::link
