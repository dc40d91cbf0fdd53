#include "planning_host/learn/link_executor.hpp"

#include <stdexcept>

namespace rig::learn {

namespace {

constexpr std::string_view kObserve = "observe";  // an assignment that reads the facts only

std::string facts_text(const strips::Task& task, const strips::State& s) { return task.to_string(s); }

}  // namespace

LinkActionExecutor::LinkActionExecutor(const strips::Task& task, std::function<bool()> pump, int resend_after_steps)
    : task_(task), pump_(std::move(pump)), resend_after_steps_(resend_after_steps) {}

void LinkActionExecutor::attach(link::LinkEndpoint& endpoint, std::function<std::uint64_t()> now_us) {
  endpoint_ = &endpoint;
  now_us_ = std::move(now_us);
}

void LinkActionExecutor::send_current() {
  link::LearnBuffer buf;
  const std::size_t n = link::encode_learn_assign({next_, 0, action_text_}, buf);
  if (n == 0) throw std::runtime_error("learn over the link: action text too long: " + action_text_);
  must_send_ = endpoint_->send_large(link::LargeKind::LearnAssign, std::span(buf.data(), n), now_us_()) !=
               link::SendStatus::Accepted;
}

void LinkActionExecutor::wait_for(std::uint32_t primitive) {
  answered_ = false;
  must_send_ = true;
  int quiet = 0;
  while (!answered_) {
    if (must_send_ && !endpoint_->large_in_progress()) send_current();
    if (!pump_())
      throw std::runtime_error("learn over the link: no report for primitive " + std::to_string(primitive) + " " +
                               action_text_);
    if (!answered_ && ++quiet >= resend_after_steps_) {  // the peer may have restarted and lost it
      quiet = 0;
      ++resends_;
      must_send_ = true;
    }
  }
}

bool LinkActionExecutor::try_action(int g) {
  ++next_;
  action_text_ = task_.action_name(g);
  wait_for(next_);
  return applied_;
}

strips::State LinkActionExecutor::observe() {
  if (next_ == 0) {  // nothing reported yet: ask for the facts
    ++next_;
    action_text_ = std::string(kObserve);
    wait_for(next_);
  }
  return facts_;
}

void LinkActionExecutor::on_large_message(link::LargeKind kind, std::span<const std::uint8_t> bytes) {
  if (kind != link::LargeKind::LearnReport) return;
  link::LearnReport r;
  if (!link::decode_learn_report(bytes, r).empty() || r.primitive != next_ || answered_) return;  // old or duplicate
  applied_ = r.applied;
  from_log_ += r.from_log;
  facts_ = parse_facts(r.facts);
  answered_ = true;
}

void LinkActionExecutor::on_link_event(const link::LinkEvent& e) {
  // A reset discards what was in flight; the assignment goes again, with the same number.
  if (e.kind == link::LinkEvent::Kind::PeerRestarted) must_send_ = !answered_;
}

strips::State LinkActionExecutor::parse_facts(std::string_view facts) const {
  strips::State s;
  std::size_t i = 0;
  while ((i = facts.find('(', i)) != std::string_view::npos) {
    const std::size_t close = facts.find(')', i);
    if (close == std::string_view::npos) break;
    const std::string_view inner = facts.substr(i + 1, close - i - 1);
    pddl::Atom a;
    std::size_t p = 0;
    while (p < inner.size()) {
      const std::size_t sp = inner.find(' ', p);
      const std::string_view word = inner.substr(p, sp == std::string_view::npos ? inner.size() - p : sp - p);
      if (!word.empty()) (a.pred.empty() ? a.pred : a.args.emplace_back()) = std::string(word);
      if (sp == std::string_view::npos) break;
      p = sp + 1;
    }
    const int id = task_.find_atom(a);
    if (id < 0) throw std::runtime_error("learn over the link: the report names an unknown fact " + a.to_string());
    s.set(id, true);
    i = close + 1;
  }
  return s;
}

void ExperimentServer::attach(link::LinkEndpoint& endpoint, std::function<std::uint64_t()> now_us) {
  endpoint_ = &endpoint;
  now_us_ = std::move(now_us);
}

void ExperimentServer::report(bool from_log) {
  const std::string facts = facts_text(task_, world_.state());
  link::LearnBuffer buf;
  const std::size_t n = link::encode_learn_report({last_, last_ok_, from_log, facts}, buf);
  pending_from_log_ = from_log;
  pending_ = n == 0 || endpoint_->send_large(link::LargeKind::LearnReport, std::span(buf.data(), n), now_us_()) !=
                           link::SendStatus::Accepted;
}

void ExperimentServer::poll() {
  if (pending_ && !endpoint_->large_in_progress()) report(pending_from_log_);
}

void ExperimentServer::on_large_message(link::LargeKind kind, std::span<const std::uint8_t> bytes) {
  if (kind != link::LargeKind::LearnAssign) return;
  link::LearnAssign a;
  if (!link::decode_learn_assign(bytes, a).empty()) return;
  if (a.primitive == last_) {  // the report was lost (or the planner restarted): answer again
    ++repeats_;
    report(true);
    return;
  }
  if (a.primitive != last_ + 1) {  // older than the last: a stale copy
    ++stale_;
    return;
  }
  int g = -1;
  if (a.action != kObserve) {
    const std::string text(a.action);
    for (int cand = 0; cand < static_cast<int>(task_.actions().size()) && g < 0; ++cand)
      if (task_.action_name(cand) == text) g = cand;
    if (g < 0) return;  // not an action of this task: never applied, never answered
  }
  last_ = a.primitive;
  last_ok_ = g < 0 || world_.execute(g);
  if (g >= 0) log_.push_back({a.primitive, g, last_ok_});
  report(false);
}

}  // namespace rig::learn
