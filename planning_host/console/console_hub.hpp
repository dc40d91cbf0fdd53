// ConsoleHub: where the planner's thread and the console's server threads meet. No
// locks are held across I/O, and the planner's side never waits on a client:
//   - publish(msg)    the planner thread hands a message (JSON text) to every client's
//                     bounded queue; a full queue drops its OLDEST message and counts it,
//                     so a slow or vanished browser costs the link loop one copy per
//                     message and nothing else;
//   - submit(cmd)     a server thread puts a parsed operator command into the bounded
//                     inbox (full: refused at once) and may wait for its answer;
//   - drain()         the planner thread takes the inbox at its safe point and answers
//                     each entry with answer().
// Thread-safe; the hub outlives the server that uses it.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "planning_host/operator_command.hpp"

namespace rig::planning {

class ClientQueue {
 public:
  explicit ClientQueue(std::size_t capacity) : capacity_(capacity) {}
  // Never blocks; drops the oldest message when full.
  void push(std::string msg);
  // The oldest message, waiting up to `wait`; nullopt on timeout or once closed.
  std::optional<std::string> pop(std::chrono::milliseconds wait);
  void close();
  bool closed() const;
  std::uint64_t dropped() const;
  std::size_t size() const;

 private:
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::string> q_;
  std::size_t capacity_;
  std::uint64_t dropped_ = 0;
  bool closed_ = false;
};

struct PendingCommand {
  OperatorCommand command;
  std::string source;  // who sent it ("http 127.0.0.1"), for the log
  // Filled by ConsoleHub::answer.
  std::mutex mu;
  std::condition_variable cv;
  bool answered = false;
  bool accepted = false;
  std::string text;
};

struct HubStats {
  std::size_t clients = 0;
  std::uint64_t dropped = 0;            // messages dropped from full client queues, all clients
  std::uint64_t inbox_refused = 0;      // commands refused because the inbox was full
  std::uint64_t refused = 0;            // requests the server refused: foreign Host or Origin, no token
};

class ConsoleHub {
 public:
  explicit ConsoleHub(std::size_t queue_capacity = 512, std::size_t inbox_capacity = 16)
      : queue_capacity_(queue_capacity), inbox_capacity_(inbox_capacity) {}

  // A new client's queue, starting with the welcome message and the latest snapshot.
  std::shared_ptr<ClientQueue> connect();
  void disconnect(const std::shared_ptr<ClientQueue>& q);
  // The message every new client gets first (the map); kept.
  void set_welcome(std::string msg);
  // To every client. A snapshot is also kept as the latest (for new clients, `status`).
  void publish(const std::string& msg);
  void publish_snapshot(std::string msg);
  std::string latest_snapshot() const;

  // nullptr when the inbox is full.
  std::shared_ptr<PendingCommand> submit(OperatorCommand c, std::string source);
  std::vector<std::shared_ptr<PendingCommand>> drain();
  static void answer(PendingCommand& p, bool accepted, std::string text);
  // Waits for the planner's answer; false on timeout.
  static bool wait_answer(PendingCommand& p, std::chrono::milliseconds wait);

  // The server refused a request (console_server.hpp); counted for the snapshot.
  void count_refused();

  // Closes every client queue (their writers end) and refuses new clients.
  void shut_down();
  HubStats stats() const;

 private:
  mutable std::mutex mu_;
  std::vector<std::shared_ptr<ClientQueue>> clients_;
  std::deque<std::shared_ptr<PendingCommand>> inbox_;
  std::string welcome_, snapshot_;
  std::size_t queue_capacity_, inbox_capacity_;
  std::uint64_t dropped_gone_ = 0;  // dropped counts of clients that have left
  std::uint64_t inbox_refused_ = 0;
  std::uint64_t refused_ = 0;
  bool shut_ = false;
};

}  // namespace rig::planning
