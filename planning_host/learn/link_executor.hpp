// link_executor: the learner's experiments executed at the other end of the CAN link
// (issue 11, requirement 4; PROTOCOL.md §13): LinkActionExecutor is the planner's
// strips::ActionExecutor; each try_action() is one LearnAssign (a numbered primitive) and
// waits for its LearnReport, whose facts observe() returns. After a session reset (the peer
// restarted, or the link came back) the unanswered assignment is sent again with the same
// number. The executing end is control_host/experiment_server.hpp (exactly once by number)
// in front of the arm (firmware_sim/manipulator_world.hpp).
//
// Journal (a planner killed mid-run): every answered primitive is appended to a text file,
// one line "N applied|refused ACTION<TAB>FACTS". A planner started again with the same file
// runs the learner from the start, answering primitives 1..k from the journal (the learner
// is deterministic, so it asks for the same actions; a different one is an error naming
// it), and goes on to the link at k + 1 — which the control host may already have performed
// (the planner died before noting its report): it answers that from memory.
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "link/learn_wire.hpp"
#include "link/session.hpp"
#include "strips/strips.hpp"

namespace rig::learn {

class LinkActionExecutor final : public strips::ActionExecutor, public link::LinkListener {
 public:
  // `pump` runs the link one step (moves frames, advances time); false = give up (the
  // executor then throws std::runtime_error naming the primitive: no answer is not a result).
  // `resend_after_steps`: pump steps without a report before the assignment is sent again.
  LinkActionExecutor(const strips::Task& task, std::function<bool()> pump, int resend_after_steps = 400);
  ~LinkActionExecutor() override;
  LinkActionExecutor(const LinkActionExecutor&) = delete;
  LinkActionExecutor& operator=(const LinkActionExecutor&) = delete;
  void attach(link::LinkEndpoint& endpoint, std::function<std::uint64_t()> now_us);
  // Opens (creating) the journal and loads what it holds; an error names file and line.
  std::optional<std::string> open_journal(const std::string& path);
  int replayed() const { return replayed_; }  // primitives answered from the journal

  bool try_action(int g) override;
  strips::State observe() override;  // the facts of the last report (the initial ones first)
  std::uint32_t primitives_sent() const { return next_; }
  int resends() const { return resends_; }
  int answered_from_log() const { return from_log_; }

  void on_message(const link::AppMessage&) override {}
  void on_large_message(link::LargeKind kind, std::span<const std::uint8_t> bytes) override;
  void on_link_event(const link::LinkEvent& e) override;

 private:
  void send_current();
  void wait_for(std::uint32_t primitive);
  strips::State parse_facts(std::string_view facts) const;
  bool replay(std::uint32_t primitive);  // answers from the journal when it holds `primitive`
  void note();                           // appends the answer of next_ to the journal

  struct Entry {
    std::string action;
    bool applied;
    strips::State facts;
  };
  std::vector<Entry> journal_;
  std::FILE* journal_file_ = nullptr;
  int replayed_ = 0;

  const strips::Task& task_;
  std::function<bool()> pump_;
  int resend_after_steps_;
  link::LinkEndpoint* endpoint_ = nullptr;
  std::function<std::uint64_t()> now_us_;
  std::uint32_t next_ = 0;  // the primitive in flight (0: none yet; 0 asks for the facts)
  std::string action_text_;
  bool answered_ = false, applied_ = false, must_send_ = false;
  strips::State facts_;
  int resends_ = 0, from_log_ = 0;
};

}  // namespace rig::learn
