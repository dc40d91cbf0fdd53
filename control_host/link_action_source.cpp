#include "control_host/link_action_source.hpp"

#include <cmath>

#include "control_host/executive.hpp"

namespace rig::control {

namespace {
constexpr std::uint16_t kIdMod = link::kActionIdModulus;
std::uint16_t id_add(std::uint16_t id, unsigned k) { return static_cast<std::uint16_t>((id + k) % kIdMod); }
}  // namespace

LinkActionSource::LinkActionSource(const route::RouteMap& model_map, util::LogSink* log)
    : map_(model_map), log_(log) {}

void LinkActionSource::log(const util::TextLine& t) const {
  if (log_) log_->line(t.view());
}

bool LinkActionSource::is_new_id(std::uint16_t id) const {
  if (!have_id_) return true;
  const unsigned ahead = (id + kIdMod - last_id_) % kIdMod;
  return ahead != 0 && ahead < kIdMod / 2;
}

LinkActionSource::Tracked* LinkActionSource::track(std::uint16_t id) {
  for (Tracked& t : tracked_)
    if (t.used && t.id == id) return &t;
  return nullptr;
}

void LinkActionSource::untrack(std::uint16_t id) {
  if (Tracked* t = track(id)) t->used = false;
}

// Actions alive here at once: the inbox, the executive's queue and the one running; each is
// tracked, so the tracked count is exact and the outbox bound below holds.
static_assert(LinkActionSource::kInboxCapacity + Executive::kQueueCapacity + 1 <=
              LinkActionSource::kTrackCapacity);
static_assert(2 * LinkActionSource::kTrackCapacity + 1 + LinkActionSource::kLinkUpBurst +
                  LinkActionSource::kCancelRanges + 2 <=
              LinkActionSource::kOutboxCapacity);

std::size_t LinkActionSource::committed_outbox() const {
  std::size_t tracked = 0, ranges = 0;
  for (const Tracked& t : tracked_) tracked += t.used ? 1 : 0;
  for (const CancelRange& r : cancels_) ranges += r.used ? 1 : 0;
  return outbox_.size() + 2 * tracked + ranges + (1 - requests_in_outbox_) +
         (resync_due_ ? kLinkUpBurst : 0);
}

bool LinkActionSource::ready_for_message() const {
  bool free_range = false;
  for (const CancelRange& r : cancels_) free_range = free_range || !r.used;
  return free_range && committed_outbox() + 2 <= kOutboxCapacity;
}

void LinkActionSource::queue_out(const link::AppMessage& m) {
  if (outbox_.full()) {
    ++stats_.outbox_full;  // unreachable (kOutboxCapacity); kept so a broken bound shows
    return;
  }
  if (std::holds_alternative<link::ActionRequestMsg>(m)) ++requests_in_outbox_;
  outbox_.push_back(m);
}

void LinkActionSource::pump(std::uint64_t now_us) {
  now_us_ = now_us;
  if (!endpoint_) return;
  while (!outbox_.empty()) {
    const link::SendStatus st = endpoint_->send(outbox_.front(), now_us);
    if (st == link::SendStatus::WindowFull) break;  // later: the window frees up
    // Invalid never becomes sendable: dropped and counted, so it cannot hold up every
    // message behind it.
    if (st == link::SendStatus::Invalid) ++stats_.unsendable;
    if (std::holds_alternative<link::ActionRequestMsg>(outbox_.front())) --requests_in_outbox_;
    outbox_.pop_front();
  }
}

void LinkActionSource::queue_resync(const route::ExecReport& where) {
  link::ResyncStateMsg m;
  if (link::make_resync(where, m)) queue_out(m);
  else ++stats_.unsendable;
}

// ---- ActionSource -------------------------------------------------------------------

std::size_t LinkActionSource::request_actions(std::span<ActionItem> out) {
  std::size_t n = 0;
  while (n < out.size() && !inbox_.empty()) {
    out[n++] = inbox_.front();
    inbox_.pop_front();
  }
  if (n > 0) {
    request_open_ = false;
    request_retry_us_ = kRequestRetry_us;
  }
  // One request waiting for the window says it all; a repeat waits until it is sent.
  if (n == 0 && !out.empty() && endpoint_ && endpoint_->is_up() && requests_in_outbox_ == 0 &&
      (!request_open_ || now_us_ - request_sent_us_ >= request_retry_us_)) {
    if (request_open_) request_retry_us_ = std::min(request_retry_us_ * 2, kRequestRetryMax_us);
    const auto want = static_cast<std::uint8_t>(std::min<std::size_t>(out.size(), 255));
    queue_out(link::ActionRequestMsg{.want = want, .free_slots = want});
    request_open_ = true;
    request_sent_us_ = now_us_;
    ++stats_.requests;
  }
  return n;
}

std::size_t LinkActionSource::poll_cancellations(std::span<std::uint16_t> out) {
  std::size_t n = 0;
  for (CancelRange& r : cancels_) {
    if (!r.used) continue;
    for (unsigned k = 0; k < r.count && k < 32; ++k) {
      const std::uint32_t bit = 1u << k;
      if ((r.asked_mask & bit) && !(r.done_mask & bit)) {
        if (n == out.size()) return n;
        out[n++] = id_add(r.first, k);
        r.asked_mask &= ~bit;  // asked once; the answer comes in on_cancel_result
      }
    }
  }
  return n;
}

void LinkActionSource::on_cancel_result(std::uint16_t id, bool cancelled) {
  for (CancelRange& r : cancels_) {
    if (!r.used) continue;
    const unsigned k = (id + kIdMod - r.first) % kIdMod;
    if (k < r.count && !(r.done_mask & (1u << k))) {
      settle(r, k, cancelled);
      if (cancelled) untrack(id);
      finish_range_if_done(r);
      return;
    }
  }
}

void LinkActionSource::on_action_started(std::uint16_t id) {
  if (!image_) return;
  const Tracked* t = track(id);
  image_->have_started = 1;
  image_->running = 1;
  image_->last_started_id = id;
  image_->running_action = static_cast<std::uint8_t>(t ? t->action : route::Action::Stop);
  image_->running_from_x = t ? t->from.x : present_.last_decision_point.x;
  image_->running_from_y = t ? t->from.y : present_.last_decision_point.y;
  save_core();
}

void LinkActionSource::save_core() {
  if (core_ && image_) core_->write(*image_);
}

void LinkActionSource::keep_report(const link::ExecReportMsg& m) {
  if (reports_.full()) reports_.pop_front();  // keep the newest kReportRing
  reports_.push_back(m);
  if (!image_) return;
  static_assert(CoreImage::kReports == kReportRing);
  image_->report_count = static_cast<std::uint8_t>(reports_.size());
  for (std::size_t i = 0; i < reports_.size(); ++i) image_->reports[i] = reports_[i];
}

std::optional<util::TextLine> LinkActionSource::restore_problem(const CoreImage& image) const {
  auto problem = core_image_problem(image);
  if (problem) return problem;
  problem.emplace();  // one TextLine for every check below (the firmware's stack is small)
  util::TextLine& t = *problem;
  // On this map: a position elsewhere cannot be the robot's.
  const auto off_map = [&](const char* what, std::int32_t x, std::int32_t y) {
    if (map_.in_bounds({x, y})) return false;
    t.str(what).str(" (").num(x).str(",").num(y).str(") is off the ").num(map_.width()).str("x")
        .num(map_.height()).str(" map");
    return true;
  };
  if (off_map("decision point", image.dp_x, image.dp_y)) return problem;
  if (image.running && off_map("running action's cell", image.running_from_x, image.running_from_y))
    return problem;
  const double reach_m = (map_.width() + map_.height()) * route::kCellPitch_m;
  if (std::fabs(image.distance_since_dp_m) > reach_m) {
    t.str("distance_since_dp_m ").fixed(image.distance_since_dp_m, 6).str(" m leaves the map");
    return problem;
  }
  return std::nullopt;
}

RestoreResult LinkActionSource::restore(const CoreImage& image) {
  if (auto problem = restore_problem(image)) {
    // Nothing of it is used: as if there were no core (the executive keeps --start).
    log(util::TextLine().str("[ctrl] core memory image rejected: ").str(problem->view()).str("; starting afresh"));
    return RestoreResult::Rejected;
  }
  present_ = {.ok = true, .reason = route::FailReason::None,
              .last_decision_point = {image.dp_x, image.dp_y},
              .heading = static_cast<route::Dir>(image.heading),
              .distance_since_dp_m = image.distance_since_dp_m,
              .position_trusted = (image.flags & CoreImage::kFlagPositionUntrusted) == 0};
  if (image.have_started) {
    have_id_ = true;
    last_id_ = image.last_started_id;  // what was queued but never started comes again
  }
  reports_.clear();
  for (std::size_t i = 0; i < std::min<std::size_t>(image.report_count, kReportRing); ++i)
    reports_.push_back(image.reports[i]);
  resync_due_ = true;
  if (image_) *image_ = image;
  if (!image.running) return RestoreResult::Resumed;
  interrupted_due_ = true;
  interrupted_id_ = image.last_started_id;
  interrupted_from_ = {image.running_from_x, image.running_from_y};
  have_stale_window_ = true;  // what was planned after it is void, as after any failure
  failed_id_ = image.last_started_id;
  return RestoreResult::ResumedInterrupted;
}

void LinkActionSource::on_action_finished(std::uint16_t id, const route::ExecReport& report) {
  present_ = report;
  const Tracked* t = track(id);
  const route::Cell from = t ? t->from.cell() : report.last_decision_point;
  link::ExecReportMsg m;
  switch (link::make_exec_report(id, report, from, m)) {
    case link::ExecReportFit::FarDecisionPoint:
    case link::ExecReportFit::Fits:
      queue_out(m);
      keep_report(m);
      ++stats_.reports;
      // Too far from the action's cell for one frame: the absolute position follows.
      if (m.far_decision_point()) queue_resync(report);
      break;
    case link::ExecReportFit::Invalid:
      ++stats_.bad_reports;  // the executive produced a report no frame can carry
      queue_resync(report);
      break;
  }
  untrack(id);
  if (image_) {
    image_->running = 0;
    save_core();
  }
  if (!report.ok) {
    request_retry_us_ = kRequestRetry_us;
    have_stale_window_ = true;
    failed_id_ = id;
    // Everything planned beyond a failure is void: the planner will cancel it.
    while (!inbox_.empty()) {
      remember_discarded(inbox_.front().id);
      untrack(inbox_.front().id);
      inbox_.pop_front();
    }
  }
  if (log_) {  // no heap here: this runs inside the executive's tick
    const char heading[2] = {route::dir_letter(report.heading), 0};
    log(util::TextLine().str("[ctrl] #").unum(id).str(" ")
            .str(report.ok ? std::string_view("ok") : route::fail_reason_name(report.reason))
            .str(" at (").num(report.last_decision_point.x).str(",").num(report.last_decision_point.y)
            .str(") heading ").str(heading).str(", ").fixed(report.distance_since_dp_m, 2).str(" m since"));
  }
}

void LinkActionSource::on_action_discarded(std::uint16_t id) {
  remember_discarded(id);
  untrack(id);
}

void LinkActionSource::remember_discarded(std::uint16_t id) {
  if (discarded_.full()) discarded_.pop_front();  // keep the newest kDiscardedRing
  discarded_.push_back(id);
}

bool LinkActionSource::is_discarded(std::uint16_t id) const {
  for (std::size_t i = 0; i < discarded_.size(); ++i)
    if (discarded_[i] == id) return true;
  return false;
}

bool LinkActionSource::in_inbox_remove(std::uint16_t id) {
  for (std::size_t i = 0; i < inbox_.size(); ++i) {
    if (inbox_[i].id != id) continue;
    inbox_.erase(i);
    return true;
  }
  return false;
}

// ---- LinkListener -------------------------------------------------------------------

void LinkActionSource::on_message(const link::AppMessage& m) {
  if (const auto* a = std::get_if<link::ActionAssignMsg>(&m)) take_assign(*a);
  else if (const auto* c = std::get_if<link::CancelMsg>(&m)) take_cancel(*c);
}

void LinkActionSource::take_assign(const link::ActionAssignMsg& a) {
  if (!is_new_id(a.action_id)) {
    ++stats_.duplicate_assigns;
    return;
  }
  if (have_stale_window_) {
    const unsigned after = (a.action_id + kIdMod - failed_id_) % kIdMod;
    if (after >= 1 && after <= link::kFailureIdGap) {
      // Planned before the planner knew of the failure (link::kFailureIdGap).
      ++stats_.stale_assigns;
      remember_discarded(a.action_id);
      return;
    }
    have_stale_window_ = false;  // the first action planned after the failure
  }
  ActionItem item{.id = a.action_id, .action = a.action, .from = a.state, .to = a.state};
  switch (a.action) {
    case route::Action::GoAhead: {
      const auto leg = map_.next_decision_point(a.state);
      if (!leg) {
        // The planner's map and ours disagree; the executive will find out and fail.
        ++stats_.bad_assigns;
      } else {
        item.to.x = leg->end.x;
        item.to.y = leg->end.y;
      }
      break;
    }
    case route::Action::TurnLeft: item.to.dir = route::turn_left(a.state.dir); break;
    case route::Action::TurnRight: item.to.dir = route::turn_right(a.state.dir); break;
    case route::Action::TurnAround: item.to.dir = route::turn_around(a.state.dir); break;
    case route::Action::Stop: break;
  }
  if (inbox_.full()) return;  // cannot happen: we never ask for more
  have_id_ = true;
  last_id_ = a.action_id;
  inbox_.push_back(item);
  ++stats_.assigns;
  for (Tracked& t : tracked_)
    if (!t.used) {
      t = {a.action_id, a.state, a.action, true};
      break;
    }
}

void LinkActionSource::take_cancel(const link::CancelMsg& c) {
  ++stats_.cancels;
  CancelRange* r = nullptr;
  for (CancelRange& x : cancels_)
    if (!x.used) { r = &x; break; }
  if (!r) return;  // cannot happen: ready_for_message() keeps a range free
  *r = CancelRange{.first = c.first_action_id, .count = std::min<std::uint8_t>(c.count, 32),
                   .used = true};
  for (unsigned k = 0; k < r->count; ++k) {
    const std::uint16_t id = id_add(r->first, k);
    if (in_inbox_remove(id)) {
      untrack(id);
      settle(*r, k, true);
    } else if (is_discarded(id) || is_new_id(id)) {
      if (is_new_id(id)) {  // never received: a late copy must not run
        have_id_ = true;
        last_id_ = id;
      }
      settle(*r, k, true);
    } else if (track(id)) {
      r->asked_mask |= 1u << k;  // in the executive's queue or running: ask it
    } else {
      settle(*r, k, false);  // finished (its report is on its way)
    }
  }
  finish_range_if_done(*r);
}

void LinkActionSource::settle(CancelRange& r, unsigned k, bool cancelled) {
  r.done_mask |= 1u << k;
  ++r.settled;
  if (cancelled) {
    ++r.cancelled;
    ++stats_.cancelled;
  }
}

void LinkActionSource::finish_range_if_done(CancelRange& r) {
  if (!r.used || r.settled < r.count) return;
  queue_out(link::CancelConfirmMsg{.first_action_id = r.first, .count = r.count,
                                   .cancelled = r.cancelled});
  log(util::TextLine().str("[ctrl] cancel #").unum(r.first).str("+").unum(r.count).str(": ")
          .unum(r.cancelled).str(" cancelled"));
  r.used = false;
}

void LinkActionSource::on_link_event(const link::LinkEvent& e) {
  switch (e.kind) {
    case link::LinkEvent::Kind::PeerRestarted:
      resync_due_ = true;
      outbox_.clear();  // the old session is gone; what matters is resent below
      requests_in_outbox_ = 0;
      request_open_ = false;
      request_retry_us_ = kRequestRetry_us;
      for (CancelRange& r : cancels_) r.used = false;
      log(util::TextLine().str("[ctrl] planner restarted (epoch ").unum(e.peer_epoch).str(")"));
      break;
    case link::LinkEvent::Kind::LinkUp:
      log(util::TextLine().str("[ctrl] link up (planner epoch ").unum(e.peer_epoch).str(")"));
      if (resync_due_) {
        resync_due_ = false;
        queue_resync(present_);
        for (std::size_t i = 0; i < reports_.size(); ++i) {
          queue_out(reports_[i]);
          ++stats_.reports_resent;
        }
        if (interrupted_due_) {
          interrupted_due_ = false;
          route::ExecReport r = present_;
          r.ok = false;
          r.reason = route::FailReason::Interrupted;
          link::ExecReportMsg m;
          if (link::make_exec_report(interrupted_id_, r, interrupted_from_, m) != link::ExecReportFit::Invalid) {
            queue_out(m);
            keep_report(m);
            if (m.far_decision_point()) queue_resync(r);
            ++stats_.reports;
          }
          if (image_) {
            image_->running = 0;
            save_core();
          }
          log(util::TextLine().str("[ctrl] #").unum(interrupted_id_)
                  .str(" was running when the last incarnation stopped: reported interrupted"));
        }
      }
      break;
    case link::LinkEvent::Kind::LinkDown:
      log(util::TextLine().str("[ctrl] link down"));
      break;
  }
}

}  // namespace rig::control
