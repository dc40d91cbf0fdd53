// link_executor: the learner's experiments executed at the other end of the CAN link
// (issue 11, requirement 4; PROTOCOL.md §13). Two halves:
//   LinkActionExecutor  the planner's strips::ActionExecutor: each try_action() is one
//                       LearnAssign (a numbered primitive) and waits for its LearnReport,
//                       whose facts observe() returns. After a session reset (the peer
//                       restarted, or the link came back) the unanswered assignment is sent
//                       again with the same number.
//   ExperimentServer    the executing end's rule: applies primitive n to the true world only
//                       when n is the next number; answers a repeat of the last one from its
//                       log without touching the world (so a lost report never makes the arm
//                       act twice); ignores older numbers. Its application log is the oracle
//                       of the tests.
// Status: the server runs beside the world in-process (tests over the in-process bus); the
// rig's version — the world in firmware_sim, the server in the control host — is not built
// yet (planning_host/learn/README.md, "On the rig").
#pragma once

#include <cstdint>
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
  void attach(link::LinkEndpoint& endpoint, std::function<std::uint64_t()> now_us);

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

class ExperimentServer final : public link::LinkListener {
 public:
  ExperimentServer(const strips::Task& task, strips::World& world) : task_(task), world_(world) {}
  void attach(link::LinkEndpoint& endpoint, std::function<std::uint64_t()> now_us);
  // Sends the report of the last primitive again if it could not go out; call each step.
  void poll();

  struct Applied {
    std::uint32_t primitive;
    int action;
    bool ok;
  };
  const std::vector<Applied>& application_log() const { return log_; }
  int repeats_answered() const { return repeats_; }
  int stale_ignored() const { return stale_; }

  void on_message(const link::AppMessage&) override {}
  void on_large_message(link::LargeKind kind, std::span<const std::uint8_t> bytes) override;
  void on_link_event(const link::LinkEvent&) override {}

 private:
  void report(bool from_log);

  const strips::Task& task_;
  strips::World& world_;
  link::LinkEndpoint* endpoint_ = nullptr;
  std::function<std::uint64_t()> now_us_;
  std::uint32_t last_ = 0;  // the last primitive applied
  bool last_ok_ = false;
  bool pending_ = false;    // a report waits for room in the window
  bool pending_from_log_ = false;
  std::vector<Applied> log_;
  int repeats_ = 0, stale_ = 0;
};

}  // namespace rig::learn
