#include "planning_host/learn/link_executor.hpp"

#include <stdexcept>

namespace rig::learn {

namespace {

constexpr std::string_view kObserve = "observe";  // an assignment that reads the facts only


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

LinkActionExecutor::~LinkActionExecutor() {
  if (journal_file_) std::fclose(journal_file_);
}

std::optional<std::string> LinkActionExecutor::open_journal(const std::string& path) {
  if (std::FILE* in = std::fopen(path.c_str(), "r")) {
    std::string line;
    int number = 0;
    for (int c = std::fgetc(in); c != EOF; c = std::fgetc(in)) {
      if (c != '\n') {
        line += static_cast<char>(c);
        continue;
      }
      ++number;
      const std::string where = path + ":" + std::to_string(number) + ": ";
      const std::size_t sp1 = line.find(' '), sp2 = line.find(' ', sp1 + 1), tab = line.find('\t');
      if (sp1 == std::string::npos || sp2 == std::string::npos || tab == std::string::npos || tab < sp2 ||
          line.substr(0, sp1) != std::to_string(journal_.size() + 1)) {
        std::fclose(in);
        return where + "expected \"" + std::to_string(journal_.size() + 1) + " applied|refused ACTION<TAB>FACTS\"";
      }
      const std::string verdict = line.substr(sp1 + 1, sp2 - sp1 - 1);
      if (verdict != "applied" && verdict != "refused") {
        std::fclose(in);
        return where + "'" + verdict + "' is neither applied nor refused";
      }
      try {
        journal_.push_back({line.substr(sp2 + 1, tab - sp2 - 1), verdict == "applied", parse_facts(line.substr(tab + 1))});
      } catch (const std::runtime_error& e) {
        std::fclose(in);
        return where + e.what();
      }
      line.clear();
    }
    std::fclose(in);  // a last line without its newline was being written when the planner died: dropped
  }
  journal_file_ = std::fopen(path.c_str(), "a");
  if (!journal_file_) return path + ": cannot append to the journal";
  return std::nullopt;
}

bool LinkActionExecutor::replay(std::uint32_t primitive) {
  if (primitive > journal_.size()) return false;
  const Entry& e = journal_[primitive - 1];
  if (e.action != action_text_)
    throw std::runtime_error("learn over the link: the journal's primitive " + std::to_string(primitive) + " is " +
                             e.action + ", this run asks for " + action_text_ + " (another run's journal?)");
  applied_ = e.applied;
  facts_ = e.facts;
  ++replayed_;
  return true;
}

void LinkActionExecutor::note() {
  if (!journal_file_) return;
  std::fprintf(journal_file_, "%u %s %s\t%s\n", next_, applied_ ? "applied" : "refused", action_text_.c_str(),
               task_.to_string(facts_).c_str());
  std::fflush(journal_file_);  // in the kernel before the next primitive goes out
}

bool LinkActionExecutor::try_action(int g) {
  ++next_;
  action_text_ = task_.action_name(g);
  if (!replay(next_)) {
    wait_for(next_);
    note();
  }
  return applied_;
}

strips::State LinkActionExecutor::observe() {
  if (next_ == 0) {  // nothing reported yet: ask for the facts
    ++next_;
    action_text_ = std::string(kObserve);
    if (!replay(next_)) {
      wait_for(next_);
      note();
    }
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

}  // namespace rig::learn
