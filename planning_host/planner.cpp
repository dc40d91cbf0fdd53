#include "planning_host/planner.hpp"

#include <algorithm>
#include <cmath>

namespace rig::planning {

using route::Action;
using route::Cell;
using route::State;

namespace {

std::string cell_text(Cell c) { return "(" + std::to_string(c.x) + "," + std::to_string(c.y) + ")"; }
// A state as an answer word: X,Y,D (route::parse_state's form).
std::string state_choice(State s) { return std::to_string(s.x) + "," + std::to_string(s.y) + "," + route::dir_letter(s.dir); }
std::string cell_choice(Cell c) { return "clear=" + std::to_string(c.x) + "," + std::to_string(c.y); }

RouteCriterion initial_criterion(const std::string& name) {
  if (auto c = criterion_by_name(name)) return *c;
  return *criterion_by_name("manhattan");
}

std::string describe(const RouteOperatorEntry& e) {
  return std::visit(
      [](const auto& w) -> std::string {
        using W = std::decay_t<decltype(w)>;
        if constexpr (std::is_same_v<W, RouteOperatorEntry::AddRule>) return "add rule " + w.rule.name;
        else if constexpr (std::is_same_v<W, RouteOperatorEntry::RemoveRule>) return "remove rule " + w.name;
        else if constexpr (std::is_same_v<W, RouteOperatorEntry::ReplaceRule>) return "change rule " + w.rule.name;
        else if constexpr (std::is_same_v<W, RouteOperatorEntry::SetCriterion>) return "evaluation criterion " + w.criterion.name;
        else return "cell " + cell_text(w.instruction.cell) + (w.instruction.blocked ? " impassable" : " passable again");
      },
      e.what);
}

}  // namespace

Planner::Planner(route::RouteMap map, HistoryMap history, PlannerConfig config, std::function<std::string()> clock)
    : model_(std::move(map)),
      history_(std::move(history)),
      config_(std::move(config)),
      clock_(clock ? std::move(clock) : utc_now_iso8601),
      pss_(standard_rules(), initial_criterion(config_.criterion)),
      global_(model_) {
  history_.apply_to(model_);
  if (config_.global_mode) pss_.set_subgoal_fn([this](const State& s) { return subgoal_for(s); });
  else pss_.set_experience_ranking(true);
  // Applied by step_once right after the "taken in" event, so the trace reads in order.
  pss_.set_instruction_fn([this](const CellInstruction& ci) { taken_instructions_.push_back(ci); });
}

std::optional<std::string> Planner::start(State present, State goal) {
  const auto& lines = model_.lines();
  if (!lines.is_route(present.cell()))
    return "start " + route::to_string(present) + " is not on a route of the map";
  if (!lines.is_route(goal.cell())) return "goal " + route::to_string(goal) + " is not on a route of the map";
  if (!lines.is_decision_point(goal.cell()))
    return "goal " + route::to_string(goal) + " is not a decision point (the robot stops only at decision points)";
  // The robot faces a heading only along a line: turned towards it, or arriving along it.
  if (!lines.is_route(route::step(goal.cell(), goal.dir)) &&
      !lines.is_route(route::step(goal.cell(), route::turn_around(goal.dir))))
    return "goal " + route::to_string(goal) + " faces off the route: no line through " + cell_text(goal.cell()) +
           " runs " + route::dir_letter(goal.dir) + "-" + route::dir_letter(route::turn_around(goal.dir)) +
           ", so the robot can never face " + route::dir_letter(goal.dir) + " there";
  for (auto id : pss_.cancel_all_handed())
    emit({.type = TraceType::Cancel, .id = id, .note = "requested: a new goal was set"});
  present_ = present;
  goal_ = goal;
  started_ = true;
  status_ = PlannerStatus::Planning;
  unreachable_reason_.clear();
  global_.reset(goal);
  fruitless_.clear();  // another goal, another plan
  restart("");
  return std::nullopt;
}

bool Planner::compute_global(const State& from) {
  const SearchResult r = global_.compute(from);
  if (!r.found) return false;
  global_path_ = r.path;
  return true;
}

// Rules the operator removed are actions the global route must not use either (and an
// added rule's action may be used again). A change drops the global route: the next
// subgoal is computed afresh from the state it is asked for.
void Planner::restrict_global_to_rule_book() {
  Motions motions = Motions::none();
  for (const RouteRule& r : pss_.rules().rules()) motions = motions.with(r.action);
  if (motions == global_.motions()) return;
  global_.set_motions(motions);
  global_path_.clear();
}

State Planner::subgoal_for(const State& current) {
  auto it = std::find(global_path_.begin(), global_path_.end(), current);
  if (it == global_path_.end()) {
    // The local mode left the global route (operator changes, backtracking): the
    // incremental search moves its start to the virtual robot and repairs the route.
    if (!compute_global(current)) return goal_;
    it = global_path_.begin();
  }
  // Step 3: a subgoal the current state already contains is passed over.
  for (auto j = it + 1; j + 1 < global_path_.end(); ++j)
    if (j->dir != (j + 1)->dir) return *j;
  return goal_;
}

void Planner::set_unreachable(std::string why) {
  status_ = PlannerStatus::Unreachable;
  unreachable_reason_ = why;
  emit({.type = TraceType::Unreachable, .state = present_, .note = std::move(why)});
  for (auto id : pss_.cancel_all_handed())
    emit({.type = TraceType::Cancel, .id = id, .note = "requested: the goal is unreachable"});
}

void Planner::restart(std::string why) {
  if (!why.empty()) emit({.type = TraceType::Replan, .state = present_, .note = std::move(why)});
  pss_.start(present_, goal_);
  emit({.type = TraceType::DeqPPush, .state = present_});
  plan_complete_ = false;
  plan_through_ = false;
  model_changed_since_start_ = false;
  executed_since_start_ = false;
  if (present_ == goal_ && pss_.deq_e().empty()) {
    status_ = PlannerStatus::AtGoal;
    emit({.type = TraceType::Goal, .state = present_});
    return;
  }
  if (config_.global_mode && !compute_global(present_)) {
    std::string known;
    for (const auto& f : history_.entries()) known += (known.empty() ? "" : ", ") + cell_text(f.cell);
    unreachable_or_ask("no route from " + route::to_string(present_) + " to " + route::to_string(goal_) +
                    " on the known map" +
                    (global_.motions() == Motions::all() ? std::string() : std::string(" with the rules in the rule book")) +
                    (known.empty() ? std::string(" (no blockage known)") : " (known impassable: " + known + ")"));
  }
}

void Planner::note_model_changed() {
  ++model_changes_;
  fruitless_.clear();
}

void Planner::block_cell(const HistoryEntry& finding) {
  if (model_.set_blocked(finding.cell, true)) {
    global_.cell_changed(finding.cell);
    note_model_changed();
  }
  model_changed_since_start_ = true;
  history_.record(finding);
  emit({.type = TraceType::History, .state = finding.from, .finding = finding});
}

Planner::Run Planner::step_once() {
  if (replan_after_operator_) return replan_after_operator();
  RoutePss::Step s = pss_.step(model_);
  switch (s.kind) {
    case RoutePss::Kind::TookInOperator: take_in_operator(s.operator_entries); return Run::Continue;
    case RoutePss::Kind::AtGoal: plan_complete_ = true; return Run::Stop;
    case RoutePss::Kind::Expanded: trace_possibilities(s); return Run::Continue;
    case RoutePss::Kind::Pushed:
      emit({.type = TraceType::DeqPPush, .state = s.taken->reached, .other = s.state, .action = s.taken->action});
      return Run::Continue;
    case RoutePss::Kind::Backtracked: emit({.type = TraceType::Backtrack, .state = s.state}); return Run::Continue;
    case RoutePss::Kind::AwaitingCancellation: request_backtrack_cancellations(); return Run::Stop;
    case RoutePss::Kind::Exhausted: return on_exhausted();
    case RoutePss::Kind::Empty: return Run::Stop;
  }
  return Run::Stop;
}

Planner::Run Planner::continue_while_planning() const {
  return status_ == PlannerStatus::Planning && !question_ ? Run::Continue : Run::Stop;
}

Planner::Run Planner::replan_after_operator() {
  replan_after_operator_ = false;
  for (auto id : pss_.cancel_all_handed())
    emit({.type = TraceType::Cancel, .id = id, .note = "requested: an operator instruction changed the model"});
  restart("an operator instruction changed the model");
  return continue_while_planning();
}

void Planner::take_in_operator(std::size_t entries) {
  std::string what;
  for (std::size_t i = 0; i < entries && !operator_notes_.empty(); ++i) {
    what += (what.empty() ? "" : "; ") + operator_notes_.front();
    operator_notes_.erase(operator_notes_.begin());
  }
  emit({.type = TraceType::Operator, .state = present_, .note = "taken in at the safe point: " + what});
  note_model_changed();  // a rule or the criterion: the next plan may differ
  restrict_global_to_rule_book();
  apply_taken_instructions();
}

void Planner::apply_taken_instructions() {
  for (const CellInstruction& ci : taken_instructions_) {
    if (ci.blocked) {
      block_cell(HistoryEntry{ci.cell, present_, 0, 0, route::FailReason::None, 0.0, clock_(), "operator"});
    } else {
      unblock_cell(ci.cell);
    }
    replan_after_operator_ = true;
  }
  taken_instructions_.clear();
}

void Planner::unblock_cell(Cell c) {
  if (model_.set_blocked(c, false)) {
    global_.cell_changed(c);
    note_model_changed();
  }
  history_.forget(c);
  model_changed_since_start_ = true;
}

void Planner::trace_possibilities(const RoutePss::Step& s) {
  TraceEvent e{.type = TraceType::Possibilities, .state = s.state, .other = s.subgoal};
  for (const auto& p : s.possibilities)
    e.ranked.push_back({p.rule, p.action, p.state, entry_cell(p), p.reached, p.score});
  emit(std::move(e));
}

void Planner::request_backtrack_cancellations() {
  for (auto id : pss_.pending_cancellations())
    if (std::find(cancel_emitted_.begin(), cancel_emitted_.end(), id) == cancel_emitted_.end()) {
      cancel_emitted_.push_back(id);
      emit({.type = TraceType::Cancel, .id = id, .note = "requested: backtracking retracts it"});
    }
}

Planner::Run Planner::on_exhausted() {
  if (!model_changed_since_start_ && !executed_since_start_) {
    unreachable_or_ask("backtracking reached the oldest end of DEQ_P at " + route::to_string(present_) +
                    ": every possibility was tried and nothing new is known");
    return Run::Stop;
  }
  restart("backtracking reached the oldest end of DEQ_P");
  plan_through_ = true;
  return continue_while_planning();
}

void Planner::plan(std::size_t max_steps) {
  for (std::size_t i = 0; i < max_steps && started_ && status_ == PlannerStatus::Planning && !question_; ++i) {
    if (plan_complete_ && !pss_.interrupt_pending() && !replan_after_operator_) break;
    if (step_once() == Run::Stop) break;
  }
}

std::vector<Command> Planner::request_actions(std::size_t n) {
  std::vector<Command> out;
  if (!started_ || status_ != PlannerStatus::Planning || question_ || pss_.cancellations_pending()) return out;
  for (std::size_t i = 0; i < config_.max_steps && status_ == PlannerStatus::Planning && !question_; ++i) {
    const bool operator_waiting = pss_.interrupt_pending() || replan_after_operator_;
    if (!operator_waiting && streaming() && pss_.transferable() > 0) break;
    if (!operator_waiting && plan_complete_) break;
    if (step_once() == Run::Stop) break;
    if (pss_.cancellations_pending()) return out;
  }
  if (status_ != PlannerStatus::Planning || question_) return out;
  if (!streaming() && !plan_complete_) return out;
  for (const auto& e : pss_.transfer(n)) {
    emit({.type = TraceType::Transfer, .state = e.state, .other = e.target, .action = e.action, .id = e.id});
    out.push_back({e.id, e.state, e.action, e.target});
  }
  return out;
}

Planner::ReportResult Planner::on_exec_report(std::uint32_t id, const route::ExecReport& report_in) {
  const auto& q = pss_.deq_e();
  if (std::none_of(q.begin(), q.end(), [&](const auto& e) { return e.id == id; })) return ReportResult::UnknownId;
  if (q.front().id != id) {
    if (std::none_of(held_reports_.begin(), held_reports_.end(), [&](const auto& h) { return h.first == id; }))
      held_reports_.emplace_back(id, report_in);
    return ReportResult::Held;
  }
  take_report(q.front(), report_in);
  take_held_reports();
  return ReportResult::Accepted;
}

void Planner::take_report(const HandedAction& front, const route::ExecReport& report_in) {
  const HandedAction entry = front;  // a copy: DEQ_E changes below
  const route::ExecReport r = sanitised_report(report_in, entry);
  if (!r.ok && r.reason == route::FailReason::Cancelled) {
    on_cancel_confirmed(entry.id);
    return;
  }
  emit({.type = TraceType::Exec, .state = entry.state, .action = entry.action, .id = entry.id, .ok = r.ok, .report = r});
  if (r.ok) on_executed(entry);
  else on_execution_failed(entry, r);
}

void Planner::take_held_reports() {
  for (;;) {
    const auto& q = pss_.deq_e();
    std::erase_if(held_reports_, [&](const auto& h) {
      return std::none_of(q.begin(), q.end(), [&](const auto& e) { return e.id == h.first; });
    });
    if (q.empty()) return;
    const auto next = std::find_if(held_reports_.begin(), held_reports_.end(),
                                   [&](const auto& h) { return h.first == q.front().id; });
    if (next == held_reports_.end()) return;
    const route::ExecReport r = next->second;
    held_reports_.erase(next);
    take_report(q.front(), r);
  }
}

route::ExecReport Planner::sanitised_report(route::ExecReport r, const HandedAction& entry) const {
  // A report arrives over the link: a decision point off the routes, a heading out of
  // range or a distance that is not a finite number falls back to what the plan says.
  if (!model_.lines().is_decision_point(r.last_decision_point) && !(r.last_decision_point == entry.state.cell()))
    r.last_decision_point = entry.state.cell();
  if (static_cast<unsigned>(r.heading) > 3u) r.heading = entry.state.dir;
  if (static_cast<unsigned>(r.reason) > static_cast<unsigned>(route::kLastFailReason))
    r.reason = route::FailReason::Timeout;
  const double max_m = (model_.width() + model_.height()) * route::kCellPitch_m;
  if (std::isnan(r.distance_since_dp_m)) r = untrusted_at_dp(r);
  r.distance_since_dp_m = std::clamp(r.distance_since_dp_m, -max_m, max_m);  // signed
  return r;
}

void Planner::on_executed(const HandedAction& entry) {
  const auto res = pss_.confirm_executed(entry.id);
  present_ = entry.target;
  executed_since_start_ = true;
  if (res == RoutePss::Confirm::WasCancelRequested) {
    emit({.type = TraceType::Cancel, .id = entry.id, .note = "too late: the executor had already run it"});
    if (status_ == PlannerStatus::Planning) restart("a retracted action was executed");
  } else if (present_ == goal_ && pss_.deq_e().empty()) {
    status_ = PlannerStatus::AtGoal;
    emit({.type = TraceType::Goal, .state = present_});
  }
}

void Planner::on_execution_failed(const HandedAction& entry, const route::ExecReport& r) {
  // Estimate where the robot is, record the finding, drop the plan, re-plan — or, when
  // the planner cannot place the robot or judge the failure alone, ask the operator.
  const StateEstimate est = locate_failure(entry, r);
  emit({.type = TraceType::Estimate, .state = est.best(), .estimate = est});
  auto q = config_.ask_operator ? failure_question(entry, est) : std::nullopt;
  failure_places_.push_back(entry.state.cell());
  if (q) {
    drop_failed(entry);
    pending_failure_ = PendingFailure{entry, r, est};
    ask(std::move(*q));
    return;
  }
  // Re-planning (step 0) learns from a failure only through the model: the finding it
  // writes into the history map (PAPER.md §3.1). A failure that writes none, from the
  // same state, gives step 0 the same input, and planning is a deterministic simulation
  // on the model: the same possibility list, the same choice, the same action. Taking a
  // worse possibility instead, with nothing against the best, would be a guess rather
  // than trial and error; the paper leaves the abnormal states the planner cannot judge
  // to the operator's instructions (§2.3: --ask-operator). Without an operator the
  // planner retries a few times (transients) and then says why it cannot go on.
  const std::uint64_t model_before = model_changes_;
  record_failure_finding(entry, r, est);
  drop_failed(entry);
  if (model_changes_ == model_before && another_fruitless_failure(entry)) {
    present_ = est.best();
    set_unreachable(std::string(route::action_name(entry.action)) + " from " + route::to_string(entry.state) +
                    " failed " + std::to_string(config_.tries_without_change) + " times (last " +
                    std::string(route::fail_reason_name(r.reason)) +
                    ") and nothing was learned: no finding, the model unchanged, so re-planning from " +
                    route::to_string(present_) + " would only hand it out again");
    return;
  }
  replan_after_failure(entry, r, est.best());
}

bool Planner::another_fruitless_failure(const HandedAction& entry) {
  auto it = std::find_if(fruitless_.begin(), fruitless_.end(),
                         [&](const FruitlessFailures& f) { return f.state == entry.state && f.action == entry.action; });
  if (it == fruitless_.end()) it = fruitless_.insert(fruitless_.end(), {entry.state, entry.action, 0});
  return ++it->count >= config_.tries_without_change;
}

void Planner::record_failure_finding(const HandedAction& entry, const route::ExecReport& r, const StateEstimate& est) {
  if (supports_finding(r, est))
    block_cell(HistoryEntry{failure_cell(entry, est), est.from, est.along_lo, est.along_hi, r.reason,
                            r.distance_since_dp_m, clock_(), "exec"});
}

void Planner::drop_failed(const HandedAction& entry) {
  pss_.drop_failed(entry.id);
  for (auto cid : pss_.cancel_all_handed())
    emit({.type = TraceType::Cancel, .id = cid, .note = "requested: queued behind a failed action"});
}

void Planner::replan_after_failure(const HandedAction& entry, const route::ExecReport& r, State present) {
  present_ = present;
  if (status_ == PlannerStatus::Planning)
    restart("execution of " + std::string(route::action_name(entry.action)) + " failed (" +
            std::string(route::fail_reason_name(r.reason)) + ")");
}

StateEstimate Planner::locate_failure(const HandedAction& entry, const route::ExecReport& r) const {
  if (entry.action == Action::GoAhead) return estimate_state(model_, r, config_.odometry);
  // A turn happens in place: where the planner knew the robot to stand.
  StateEstimate est;
  est.from = State{entry.state.x, entry.state.y, r.heading};
  est.trusted = r.position_trusted;
  return est;
}

Cell Planner::failure_cell(const HandedAction& entry, const StateEstimate& est) {
  if (entry.action == Action::GoAhead) return route::step(est.best().cell(), est.from.dir);
  return route::step(entry.state.cell(), entry.target.dir);
}

std::optional<OperatorQuestion> Planner::failure_question(const HandedAction& entry, const StateEstimate& est) const {
  OperatorQuestion q;
  const State best = est.best();
  const bool wide = !est.trusted || est.along_lo != est.along_hi;
  const bool repeated =
      std::find(failure_places_.begin(), failure_places_.end(), entry.state.cell()) != failure_places_.end();
  if (!wide && !repeated) return std::nullopt;
  if (repeated) {
    q.kind = "repeated-failure";
    q.text = "a second failure setting out from " + cell_text(entry.state.cell()) + ": " +
             (wide ? "where did the robot stop, or give up?" : "retry from " + route::to_string(best) + ", or give up?");
  } else {
    q.kind = est.trusted ? "wide-estimate" : "lost";
    q.text = est.trusted ? "where did the robot stop?" : "the robot is lost (its position is untrusted): where is it?";
  }
  if (wide) {
    q.text += " " + est.to_string() + " spans " + std::to_string(est.along_hi - est.along_lo + 1) + " cells";
    for (int a = est.along_lo; a <= est.along_hi; ++a) q.choices.push_back(state_choice(est.at(a)));
    q.automatic = state_choice(best);
  } else {
    q.choices = {"retry"};
    q.automatic = "retry";
  }
  q.choices.push_back("give-up");
  return q;
}

void Planner::unreachable_or_ask(std::string why) {
  if (!config_.ask_operator) return set_unreachable(std::move(why));
  OperatorQuestion q{.kind = "unreachable", .text = why, .choices = {"give-up", "retry"}, .automatic = "give-up"};
  for (const auto& f : history_.entries()) q.choices.push_back(cell_choice(f.cell));
  ask(std::move(q));
}

void Planner::ask(OperatorQuestion q) {
  q.id = ++questions_asked_;
  emit({.type = TraceType::Question, .state = present_, .question = q});
  question_ = std::move(q);
}

std::optional<std::string> Planner::answer_refusal(std::uint32_t id, const std::string& choice) const {
  if (!question_) return "no question is open (question " + std::to_string(id) + ")";
  if (question_->id != id)
    return "question " + std::to_string(id) + " is not open (question " + std::to_string(question_->id) + " is)";
  const auto& c = question_->choices;
  if (std::find(c.begin(), c.end(), choice) != c.end()) return std::nullopt;
  std::string all;
  for (const auto& w : c) all += (all.empty() ? "" : ", ") + w;
  return "'" + choice + "' is not an answer to question " + std::to_string(id) + " (choices: " + all + ")";
}

std::optional<std::string> Planner::answer(std::uint32_t id, const std::string& choice) {
  if (auto why = answer_refusal(id, choice)) return why;
  const OperatorQuestion q = *question_;
  question_.reset();
  fruitless_.clear();  // the operator's word is something new: counts start afresh
  const auto answered = [&](State s) { emit({.type = TraceType::Answer, .state = s, .question = q, .note = choice}); };
  if (choice == "give-up") {
    answered(present_);
    pending_failure_.reset();
    set_unreachable("the operator gave up (question " + std::to_string(q.id) + ": " + q.text + ")");
  } else if (pending_failure_) {
    take_failure_answer(choice, answered);
  } else {
    answered(present_);
    if (choice.rfind("clear=", 0) == 0) {
      if (const auto cell = route::parse_cell(std::string_view(choice).substr(6))) unblock_cell(*cell);
    }
    restart("the operator answered question " + std::to_string(q.id) + ": " + choice);
  }
  return std::nullopt;
}

void Planner::take_failure_answer(const std::string& choice, const std::function<void(State)>& answered) {
  const PendingFailure f = *pending_failure_;
  pending_failure_.reset();
  StateEstimate est = f.estimate;
  // A candidate state: the operator places the robot; the finding lies just ahead of it.
  for (int a = est.along_lo; a <= est.along_hi; ++a)
    if (state_choice(est.at(a)) == choice) est.along_lo = est.along_hi = est.along_best = a;
  answered(est.best());
  record_failure_finding(f.entry, f.report, est);
  replan_after_failure(f.entry, f.report, est.best());
}

bool Planner::on_cancel_confirmed(std::uint32_t id) {
  if (!pss_.confirm_cancelled(id)) return false;
  emit({.type = TraceType::Cancel, .id = id, .note = "confirmed: the executor dropped it"});
  return true;
}

void Planner::note_operator(std::string what) {
  emit({.type = TraceType::Operator, .state = present_, .note = std::move(what)});
}

void Planner::retract_handed(const std::string& why) {
  for (auto id : pss_.cancel_all_handed()) emit({.type = TraceType::Cancel, .id = id, .note = "requested: " + why});
  if (started_ && status_ == PlannerStatus::Planning) restart(why);
}

void Planner::interrupt(RouteOperatorEntry entry) {
  const std::string what = describe(entry);
  operator_notes_.push_back(what);
  emit({.type = TraceType::Operator, .state = present_, .note = "entered DEQ_P with an interrupt: " + what});
  pss_.interrupt(std::move(entry));
}

}  // namespace rig::planning
