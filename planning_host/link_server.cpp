#include "planning_host/link_server.hpp"

#include <algorithm>
#include <cstdarg>
#include <sstream>
#include <utility>

namespace rig::planning {

namespace {
// Planning steps an operator command may run at its safe point (a full re-plan on the
// largest maps takes far fewer).
constexpr std::size_t kOperatorPlanSteps = 1'000'000;

link::ActionId wire_id(std::uint32_t id, std::uint32_t skip) {
  return static_cast<link::ActionId>((id + skip) % link::kActionIdModulus);
}
}  // namespace

PlannerLinkServer::PlannerLinkServer(Planner& planner, PlanJournal* journal, std::FILE* log)
    : planner_(planner), journal_(journal), log_(log) {}

void PlannerLinkServer::logf(const char* fmt, ...) {
  if (!log_) return;
  std::va_list ap;
  va_start(ap, fmt);
  std::fputs(log_prefix_.c_str(), log_);
  std::vfprintf(log_, fmt, ap);
  std::fputc('\n', log_);
  va_end(ap);
  std::fflush(log_);
}

bool PlannerLinkServer::record(const JournalEvent& e) {
  if (!journal_) return true;
  if (journal_->append(e)) return true;
  logf("journal: %s", journal_->error().c_str());
  return false;
}

std::optional<std::string> PlannerLinkServer::begin(route::State present, route::State goal,
                                                    const std::vector<JournalEvent>& replay) {
  if (replay.empty()) {
    if (auto err = planner_.start(present, goal)) return err;
    record({.kind = JournalEvent::Kind::Start, .present = present, .goal = goal});
    std::istringstream lines(planner_.history().to_text());
    for (std::string line; std::getline(lines, line);)
      if (!line.empty() && line[0] != ';')
        record({.kind = JournalEvent::Kind::History, .text = line});
    logf("start %s -> %s", route::to_string(present).c_str(), route::to_string(goal).c_str());
    note_question();
    return std::nullopt;
  }
  const JournalEvent& first = replay.front();
  if (first.kind != JournalEvent::Kind::Start)
    return "journal does not begin with a start event";
  if (!(first.goal == goal))
    return "journal is for goal " + route::to_string(first.goal) + ", not " + route::to_string(goal);
  if (auto err = planner_.start(first.present, first.goal)) return err;
  for (std::size_t i = 1; i < replay.size(); ++i) {
    const JournalEvent& e = replay[i];
    switch (e.kind) {
      case JournalEvent::Kind::Start:
        return "journal has a second start event (event " + std::to_string(i + 1) + ")";
      case JournalEvent::Kind::History: break;  // read before the planner was made
      case JournalEvent::Kind::Request:
        for (const Command& c : planner_.request_actions(e.n)) {
          handed_.push_back({c, wire_id(c.id, id_skip_), false, true});
          wire_ids_.emplace_back(c.id, handed_.back().wire);
        }
        break;
      case JournalEvent::Kind::Report: {
        planner_.on_exec_report(e.n, e.report);
        if (!e.report.ok) id_skip_ += link::kFailureIdGap;
        std::erase_if(handed_, [&](const Handed& h) { return h.command.id == e.n; });
        break;
      }
      case JournalEvent::Kind::Cancelled:
        planner_.on_cancel_confirmed(e.n);
        std::erase_if(handed_, [&](const Handed& h) { return h.command.id == e.n; });
        break;
      case JournalEvent::Kind::Question: {
        const auto& q = planner_.open_question();
        if (!q || q->id != e.n)
          return "journal event " + std::to_string(i + 1) + ": question " + std::to_string(e.n) +
                 " was asked in the journalled run but not on replay (is --ask-operator the same?)";
        questions_recorded_ = e.n;
        break;
      }
      case JournalEvent::Kind::Operator: {
        const auto c = parse_operator_command(e.text);
        if (const auto* cmd = std::get_if<OperatorCommand>(&c)) apply(*cmd);
        else return "journal event " + std::to_string(i + 1) + ": " + std::get<std::string>(c);
        break;
      }
    }
  }
  note_question();
  logf("resumed from journal: %zu events, present %s, %zu actions handed and unreported",
       replay.size(), route::to_string(planner_.present_state()).c_str(), handed_.size());
  return std::nullopt;
}

PlannerLinkServer::Handed* PlannerLinkServer::find_wire(link::ActionId w) {
  for (Handed& h : handed_)
    if (h.wire == w) return &h;
  return nullptr;
}

void PlannerLinkServer::on_message(const link::AppMessage& m) {
  if (const auto* r = std::get_if<link::ActionRequestMsg>(&m)) {
    take_request(r->want);
  } else if (const auto* rep = std::get_if<link::ExecReportMsg>(&m)) {
    take_report(*rep);
  } else if (const auto* cc = std::get_if<link::CancelConfirmMsg>(&m)) {
    take_cancel_confirm(*cc);
  } else if (const auto* rs = std::get_if<link::ResyncStateMsg>(&m)) {
    if (far_report_) {
      const link::ExecReportMsg far = *far_report_;
      far_report_.reset();
      if (Handed* h = find_wire(far.action_id)) take_report(*h, link::complete_far_report(far, *rs));
      return;
    }
    ++stats_.resyncs;
    logf("control host resynchronised: last decision point (%d,%d), heading %c, %+d cm along%s",
         rs->last_decision_point.x, rs->last_decision_point.y,
         route::dir_letter(rs->heading), rs->displacement_cm,
         rs->position_untrusted ? " (untrusted)" : "");
  }
}

void PlannerLinkServer::take_request(std::uint32_t want) {
  ++stats_.requests;
  asked_since_report_ = true;
  if (paused_ || planner_.open_question() || !gate_open()) {
    held_want_ = want;
    return;
  }
  hand_out(want);
}

void PlannerLinkServer::hand_out(std::uint32_t want) {
  if (handed_.size() >= link::kMaxUnreportedActions) return;
  want = std::min<std::uint32_t>(want, static_cast<std::uint32_t>(link::kMaxUnreportedActions - handed_.size()));
  if (want == 0) return;
  if (planner_.status() != PlannerStatus::Planning) {
    held_want_ = want;  // an interactive run's next goal serves it
    return;
  }
  if (!record({.kind = JournalEvent::Kind::Request, .n = want})) return;
  const auto commands = planner_.request_actions(want);
  for (const Command& c : commands) {
    handed_.push_back({c, wire_id(c.id, id_skip_), false, false});
    wire_ids_.emplace_back(c.id, handed_.back().wire);
  }
  if (!commands.empty()) logf("request %u: handed %zu (%s)", want, commands.size(), status_line().c_str());
  if (planner_.status() == PlannerStatus::Unreachable)
    logf("goal unreachable: %s", planner_.unreachable_reason().c_str());
  note_question();
}

void PlannerLinkServer::note_question() {
  const auto& q = planner_.open_question();
  if (!q || q->id <= questions_recorded_) return;
  std::string choices;
  for (const auto& c : q->choices) choices += (choices.empty() ? "" : " ") + c;
  record({.kind = JournalEvent::Kind::Question, .n = q->id, .text = q->kind + ": " + choices});
  questions_recorded_ = q->id;
  logf("question %u (%s): %s; answer with: %s", q->id, q->kind.c_str(), q->text.c_str(), choices.c_str());
}

void PlannerLinkServer::take_report(const link::ExecReportMsg& m) {
  Handed* h = find_wire(m.action_id);
  if (!h) {
    ++stats_.duplicate_reports;
    return;
  }
  asked_since_report_ = false;
  if (m.far_decision_point()) {
    // The absolute decision point comes in the ResyncState right behind it.
    far_report_ = m;
    return;
  }
  take_report(*h, link::to_route_report(m, h->command.state.cell()));
}

void PlannerLinkServer::take_report(Handed& h, route::ExecReport r) {
  const Command c = h.command;
  if (!record({.kind = JournalEvent::Kind::Report, .n = c.id, .report = r})) return;
  ++stats_.reports;
  if (!r.ok) {
    ++stats_.failures;
    id_skip_ += link::kFailureIdGap;  // what is planned from now on is told apart on the link
  }
  const auto result = planner_.on_exec_report(c.id, r);
  std::erase_if(handed_, [&](const Handed& x) { return x.command.id == c.id; });
  std::erase(cancel_sent_, c.id);
  logf("report #%u %s from %s: %s%s (%s)", c.id, std::string(route::action_name(c.action)).c_str(),
       route::to_string(c.state).c_str(),
       r.ok ? "ok" : std::string(route::fail_reason_name(r.reason)).c_str(),
       result == Planner::ReportResult::Accepted ? ""
       : result == Planner::ReportResult::Held ? " [held: taken after the earlier actions' reports]"
                                               : " [not accepted by the planner]",
       status_line().c_str());
  note_question();
}

void PlannerLinkServer::take_cancel_confirm(const link::CancelConfirmMsg& m) {
  // The retracted actions are the last `cancelled` of the range; the earlier ones had
  // started and will be reported.
  for (unsigned k = m.count - m.cancelled; k < m.count; ++k) {
    const auto w = static_cast<link::ActionId>((m.first_action_id + k) % link::kActionIdModulus);
    Handed* h = find_wire(w);
    if (!h) continue;
    const std::uint32_t id = h->command.id;
    if (!record({.kind = JournalEvent::Kind::Cancelled, .n = id})) return;
    planner_.on_cancel_confirmed(id);
    ++stats_.cancelled;
    std::erase_if(handed_, [&](const Handed& x) { return x.command.id == id; });
    std::erase(cancel_sent_, id);
  }
  logf("cancel confirmed: %u of %u from #%u (%s)", m.cancelled, m.count, m.first_action_id,
       status_line().c_str());
}

void PlannerLinkServer::on_large_message(link::LargeKind kind, std::span<const std::uint8_t> bytes) {
  logf("large message %s, %zu bytes (ignored)", std::string(link::large_kind_name(kind)).c_str(),
       bytes.size());
}

void PlannerLinkServer::on_link_event(const link::LinkEvent& e) {
  switch (e.kind) {
    case link::LinkEvent::Kind::LinkUp: logf("link up (peer epoch %u)", e.peer_epoch); break;
    case link::LinkEvent::Kind::LinkDown: logf("link down"); break;
    case link::LinkEvent::Kind::PeerRestarted:
      ++stats_.peer_restarts;
      // The old session's window is gone: whatever was in flight is sent again.
      for (Handed& h : handed_) h.sent = false;
      cancel_sent_.clear();
      logf("control host restarted (epoch %u, %u messages discarded): resending %zu actions",
           e.peer_epoch, e.discarded_messages, handed_.size());
      break;
  }
}

void PlannerLinkServer::pump(std::uint64_t now_us) {
  now_us_ = now_us;
  if (!paused_ && !planner_.open_question() && held_want_ && gate_open()) hand_out(std::exchange(held_want_, 0));
  if (!endpoint_) return;
  const auto wanted_back = planner_.pending_cancellations();
  // Cancellations first, newest end of DEQ_E, one Cancel per contiguous run of ids.
  // One Cancel per run of consecutive wire ids, newest end of DEQ_E.
  std::vector<const Handed*> todo;
  for (const Handed& h : handed_)
    if (std::find(wanted_back.begin(), wanted_back.end(), h.command.id) != wanted_back.end() &&
        std::find(cancel_sent_.begin(), cancel_sent_.end(), h.command.id) == cancel_sent_.end())
      todo.push_back(&h);
  for (std::size_t i = 0; i < todo.size();) {
    std::size_t j = i + 1;
    while (j < todo.size() && todo[j]->wire == (todo[j - 1]->wire + 1) % link::kActionIdModulus && j - i < 255) ++j;
    link::CancelMsg c{.first_action_id = todo[i]->wire, .count = static_cast<std::uint8_t>(j - i)};
    if (endpoint_->send(c, now_us) != link::SendStatus::Accepted) break;
    ++stats_.cancels_sent;
    for (std::size_t k = i; k < j; ++k) cancel_sent_.push_back(todo[k]->command.id);
    logf("cancel %zu action(s) from #%u", j - i, todo[i]->command.id);
    i = j;
  }
  for (Handed& h : handed_) {
    if (paused_) break;  // the robot finishes what it holds, then waits
    if (h.sent) continue;
    if (std::find(wanted_back.begin(), wanted_back.end(), h.command.id) != wanted_back.end())
      continue;  // never (re)send what the planner wants back
    link::ActionAssignMsg a{.action_id = h.wire, .action = h.command.action,
                            .state = h.command.state};
    if (endpoint_->send(a, now_us) != link::SendStatus::Accepted) break;  // window full: later
    if (h.ever_sent) ++stats_.assigns_resent;
    h.sent = h.ever_sent = true;
    ++stats_.assigns_sent;
  }
}

std::optional<std::string> PlannerLinkServer::refusal(const OperatorCommand& c) const {
  const RouteModel& m = planner_.model();
  const auto cell_text = [](route::Cell x) { return "(" + std::to_string(x.x) + "," + std::to_string(x.y) + ")"; };
  const bool running = planner_.status() == PlannerStatus::Planning;
  if (!c.robot.empty())
    return "this planning host serves one robot: a command names no robot (got '" + c.robot + ":')";
  switch (c.verb) {
    case OperatorVerb::Status: return std::nullopt;
    case OperatorVerb::Pause: if (paused_) return "the hand-over is already paused"; return std::nullopt;
    case OperatorVerb::Resume: if (!paused_) return "the hand-over is not paused"; return std::nullopt;
    case OperatorVerb::Answer: return planner_.answer_refusal(c.question, c.name);
    case OperatorVerb::Quit:
      if (!interactive_) return std::string("the run is not interactive (planning_host serve --interactive): it ends at the goal");
      return std::nullopt;
    default: break;
  }
  if (const auto& q = planner_.open_question(); q && (c.verb == OperatorVerb::Goal || c.verb == OperatorVerb::Cancel))
    return "question " + std::to_string(q->id) + " is open: answer it first (" + q->text + ")";
  if (c.verb == OperatorVerb::Goal) return std::nullopt;  // Planner::start checks the goal itself
  if (!running) return std::string("the run is over (") + (planner_.status() == PlannerStatus::AtGoal ? "at the goal" : "unreachable") + ")";
  switch (c.verb) {
    case OperatorVerb::Block:
      if (!m.lines().is_route(c.cell)) return cell_text(c.cell) + " is not on a route of the map";
      if (m.blocked(c.cell)) return cell_text(c.cell) + " is already impassable in the planner's model";
      if (c.cell == planner_.present_state().cell()) return "the robot stands on " + cell_text(c.cell);
      return std::nullopt;
    case OperatorVerb::Unblock:
      if (!m.blocked(c.cell)) return cell_text(c.cell) + " is not impassable in the planner's model";
      return std::nullopt;
    case OperatorVerb::RuleRemove:
    case OperatorVerb::RuleRestore: {
      const auto& rules = planner_.pss().rules().rules();
      const bool present = std::any_of(rules.begin(), rules.end(), [&](const auto& r) { return r.name == c.name; });
      if (c.verb == OperatorVerb::RuleRemove && !present) return "rule " + c.name + " is not in the rule book";
      if (c.verb == OperatorVerb::RuleRestore && present) return "rule " + c.name + " is already in the rule book";
      return std::nullopt;
    }
    case OperatorVerb::Mode:
      if ((c.name == "stream") == (planner_.mode() == PlanMode::Stream)) return "the planner is already in " + c.name + " mode";
      return std::nullopt;
    default: return std::nullopt;
  }
}

std::string PlannerLinkServer::apply(const OperatorCommand& c) {
  switch (c.verb) {
    case OperatorVerb::Status: return status_line();
    case OperatorVerb::Quit:
      quit_requested_ = true;
      planner_.note_operator("quit: the interactive run ends");
      return "the run ends: the planning host leaves the bus";
    case OperatorVerb::Pause:
      paused_ = true;
      planner_.note_operator("pause: no action is handed out until resume");
      return "hand-over paused: the robot finishes the " + std::to_string(handed_.size()) + " action(s) it was given, then waits";
    case OperatorVerb::Resume:
      paused_ = false;
      planner_.note_operator("resume: actions are handed out again");
      return "hand-over resumed";
    case OperatorVerb::Block:
    case OperatorVerb::Unblock:
      planner_.interrupt({RouteOperatorEntry::Instruct{CellInstruction{c.cell, c.verb == OperatorVerb::Block}}});
      break;
    case OperatorVerb::Goal:
      if (!live_goal_started_) planner_.start(planner_.present_state(), c.goal);  // replay
      planner_.note_operator("new goal " + route::to_string(c.goal) + ": re-planned from " +
                             route::to_string(planner_.present_state()));
      break;
    case OperatorVerb::Criterion:
      planner_.interrupt({RouteOperatorEntry::SetCriterion{*criterion_by_name(c.name)}});
      break;
    case OperatorVerb::RuleRemove: planner_.interrupt({RouteOperatorEntry::RemoveRule{c.name}}); break;
    case OperatorVerb::RuleRestore: planner_.interrupt({RouteOperatorEntry::AddRule{*standard_rule(c.name)}}); break;
    case OperatorVerb::Cancel: planner_.retract_handed("the operator cancelled every action not started"); break;
    case OperatorVerb::Mode:
      planner_.set_mode(c.name == "stream" ? PlanMode::Stream : PlanMode::Full);
      planner_.note_operator("mode " + c.name);
      break;
    case OperatorVerb::Answer:
      if (auto why = planner_.answer(c.question, c.name)) return "refused: " + *why;  // refusal() checked it
      break;
  }
  // The safe point: the entry is taken in and planned through now, so the cancellations
  // it causes go out with the next pump().
  planner_.plan(kOperatorPlanSteps);
  return to_text(c) + ": done";
}

OperatorAnswer PlannerLinkServer::operate(const OperatorCommand& c) {
  if (auto why = refusal(c)) {
    logf("operator %s: refused: %s", to_text(c).c_str(), why->c_str());
    return {false, *why};
  }
  if (c.verb == OperatorVerb::Goal) {
    // Planner::start checks the goal and changes nothing when it refuses it; the journal
    // line follows at once, before anything of the new plan goes on the wire.
    if (auto err = planner_.start(planner_.present_state(), c.goal)) {
      logf("operator %s: refused: %s", to_text(c).c_str(), err->c_str());
      return {false, *err};
    }
  }
  if (c.verb != OperatorVerb::Status && c.verb != OperatorVerb::Quit && !record({.kind = JournalEvent::Kind::Operator, .text = to_text(c)}))
    return {false, "the journal could not be written"};
  live_goal_started_ = c.verb == OperatorVerb::Goal;
  std::string done = apply(c);
  live_goal_started_ = false;
  logf("operator %s: %s (%s)", to_text(c).c_str(), done.c_str(), status_line().c_str());
  note_question();
  return {true, std::move(done)};
}

std::optional<std::string> PlannerLinkServer::set_goal(route::State goal, const std::string& why) {
  if (auto err = planner_.start(planner_.present_state(), goal)) return err;
  const OperatorCommand c{.verb = OperatorVerb::Goal, .goal = goal};
  if (!record({.kind = JournalEvent::Kind::Operator, .text = to_text(c)})) return "the journal could not be written";
  planner_.note_operator("goal " + route::to_string(goal) + ": " + why);
  logf("goal %s: %s (%s)", route::to_string(goal).c_str(), why.c_str(), status_line().c_str());
  return std::nullopt;
}

std::optional<link::ActionId> PlannerLinkServer::on_wire(std::uint32_t planner_id) const {
  for (const Handed& h : handed_)
    if (h.command.id == planner_id && h.sent) return h.wire;
  return std::nullopt;
}

bool PlannerLinkServer::finished() const {
  if (planner_.status() == PlannerStatus::Unreachable) return true;
  return planner_.status() == PlannerStatus::AtGoal && handed_.empty();
}

std::string PlannerLinkServer::status_line() const {
  std::string s = "present " + route::to_string(planner_.present_state());
  s += ", handed " + std::to_string(handed_.size());
  s += ", reports " + std::to_string(stats_.reports) + " (" + std::to_string(stats_.failures) +
       " failed)";
  if (endpoint_) s += ", link " + std::string(link::link_state_name(endpoint_->state()));
  if (paused_) s += ", hand-over paused";
  return s;
}

}  // namespace rig::planning
