#include "planning_host/console/console_hub.hpp"

#include <algorithm>

namespace rig::planning {

void ClientQueue::push(std::string msg) {
  {
    std::lock_guard lock(mu_);
    if (closed_) return;
    if (q_.size() >= capacity_) {
      q_.pop_front();
      ++dropped_;
    }
    q_.push_back(std::move(msg));
  }
  cv_.notify_one();
}

std::optional<std::string> ClientQueue::pop(std::chrono::milliseconds wait) {
  std::unique_lock lock(mu_);
  cv_.wait_for(lock, wait, [&] { return closed_ || !q_.empty(); });
  if (closed_ || q_.empty()) return std::nullopt;
  std::string m = std::move(q_.front());
  q_.pop_front();
  return m;
}

void ClientQueue::close() {
  {
    std::lock_guard lock(mu_);
    closed_ = true;
    q_.clear();
  }
  cv_.notify_all();
}

bool ClientQueue::closed() const {
  std::lock_guard lock(mu_);
  return closed_;
}

std::uint64_t ClientQueue::dropped() const {
  std::lock_guard lock(mu_);
  return dropped_;
}

std::size_t ClientQueue::size() const {
  std::lock_guard lock(mu_);
  return q_.size();
}

std::shared_ptr<ClientQueue> ConsoleHub::connect() {
  auto q = std::make_shared<ClientQueue>(queue_capacity_);
  std::lock_guard lock(mu_);
  if (shut_) {
    q->close();
    return q;
  }
  if (!welcome_.empty()) q->push(welcome_);
  if (!snapshot_.empty()) q->push(snapshot_);
  clients_.push_back(q);
  return q;
}

void ConsoleHub::disconnect(const std::shared_ptr<ClientQueue>& q) {
  q->close();
  std::lock_guard lock(mu_);
  const auto it = std::find(clients_.begin(), clients_.end(), q);
  if (it == clients_.end()) return;
  dropped_gone_ += q->dropped();
  clients_.erase(it);
}

void ConsoleHub::set_welcome(std::string msg) {
  std::lock_guard lock(mu_);
  welcome_ = std::move(msg);
}

void ConsoleHub::publish(const std::string& msg) {
  std::lock_guard lock(mu_);
  for (const auto& c : clients_) c->push(msg);
}

void ConsoleHub::publish_snapshot(std::string msg) {
  std::lock_guard lock(mu_);
  for (const auto& c : clients_) c->push(msg);
  snapshot_ = std::move(msg);
}

std::string ConsoleHub::latest_snapshot() const {
  std::lock_guard lock(mu_);
  return snapshot_;
}

std::shared_ptr<PendingCommand> ConsoleHub::submit(OperatorCommand c, std::string source) {
  auto p = std::make_shared<PendingCommand>();
  p->command = std::move(c);
  p->source = std::move(source);
  std::lock_guard lock(mu_);
  if (shut_ || inbox_.size() >= inbox_capacity_) {
    ++inbox_refused_;
    return nullptr;
  }
  inbox_.push_back(p);
  return p;
}

std::vector<std::shared_ptr<PendingCommand>> ConsoleHub::drain() {
  std::lock_guard lock(mu_);
  std::vector<std::shared_ptr<PendingCommand>> out(inbox_.begin(), inbox_.end());
  inbox_.clear();
  return out;
}

void ConsoleHub::answer(PendingCommand& p, bool accepted, std::string text) {
  {
    std::lock_guard lock(p.mu);
    p.answered = true;
    p.accepted = accepted;
    p.text = std::move(text);
  }
  p.cv.notify_all();
}

bool ConsoleHub::wait_answer(PendingCommand& p, std::chrono::milliseconds wait) {
  std::unique_lock lock(p.mu);
  return p.cv.wait_for(lock, wait, [&] { return p.answered; });
}

void ConsoleHub::shut_down() {
  std::vector<std::shared_ptr<ClientQueue>> clients;
  std::deque<std::shared_ptr<PendingCommand>> inbox;
  {
    std::lock_guard lock(mu_);
    shut_ = true;
    clients.swap(clients_);
    inbox.swap(inbox_);
  }
  for (const auto& c : clients) c->close();
  for (const auto& p : inbox) answer(*p, false, "the planning host is shutting down");
}

void ConsoleHub::count_refused() {
  std::lock_guard lock(mu_);
  ++refused_;
}

HubStats ConsoleHub::stats() const {
  std::lock_guard lock(mu_);
  HubStats s{.clients = clients_.size(), .dropped = dropped_gone_, .inbox_refused = inbox_refused_, .refused = refused_};
  for (const auto& c : clients_) s.dropped += c->dropped();
  return s;
}

}  // namespace rig::planning
