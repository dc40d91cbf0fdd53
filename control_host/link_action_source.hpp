// LinkActionSource: the executive's ActionSource when the planner is on the other end of
// the CAN data channel (PAPER.md §2.3: on the execution side's request, (state, action)
// pairs come over from DEQ_E; the robot executes them in order; reports go back).
//
// It is also the session's LinkListener on the control host. Messages it wants to send
// from inside callbacks are queued in a fixed outbox and go out at pump().
//
// Exactly-once across a planner restart (LinkEvent::PeerRestarted): the planner sends its
// handed, unreported actions again — ids already received are dropped here — and this side
// sends its last kReportRing reports again, which the planner ignores if it has them.
// Ids are the link's 11-bit action ids (messages.hpp), compared modulo 2048.
//
// After a failure of id k, assigns with ids in (k, k + link::kFailureIdGap] are stale
// (planned before the planner knew) and are dropped as discarded (messages.hpp).
//
// Cancellation: a Cancel range is answered by one CancelConfirm once every id in it is
// settled — ids still in the inbox, already discarded after a failure, or never received
// count as cancelled; ids in the executive's queue are asked of the executive
// (poll_cancellations / on_cancel_result); started or finished ones are not cancelled.
//
// Memory: fixed arrays only (sizes below); no allocation, ever: it builds for the firmware
// too (control_host/board/). Its log lines go to a util::LogSink. Single thread: the
// control host's loop.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "control_host/action_source.hpp"
#include "control_host/core_image.hpp"
#include "link/session.hpp"
#include "route/route_map.hpp"
#include "util/fixed_ring.hpp"
#include "util/log_sink.hpp"
#include "util/text_line.hpp"

namespace rig::control {

struct LinkSourceStats {
  std::uint32_t assigns = 0;            // ActionAssign messages accepted
  std::uint32_t duplicate_assigns = 0;  // already received (resent after a restart)
  std::uint32_t requests = 0;           // ActionRequest messages sent
  std::uint32_t reports = 0;            // ExecReport messages sent
  std::uint32_t reports_resent = 0;
  std::uint32_t cancels = 0;            // Cancel messages received
  std::uint32_t cancelled = 0;          // actions confirmed cancelled
  std::uint32_t outbox_full = 0;        // messages that found the outbox full: unreachable by
                                        // the bound at kOutboxCapacity; nonzero is a bug
  std::uint32_t bad_assigns = 0;        // assign whose go-ahead leads nowhere on the map
  std::uint32_t stale_assigns = 0;      // planned before a failure, arrived after it: dropped
  std::uint32_t bad_reports = 0;        // reports no ExecReport frame can carry (a bug)
  std::uint32_t unsendable = 0;         // messages the session refused as invalid: dropped
};

enum class RestoreResult : std::uint8_t {
  Rejected,            // a field out of range (logged): nothing restored, start afresh
  Resumed,             // estimate, ids and reports restored; nothing was running
  ResumedInterrupted,  // ... and an action was running: it is reported interrupted
};

class LinkActionSource final : public ActionSource, public link::LinkListener {
 public:
  static constexpr std::size_t kInboxCapacity = 16;   // assigned, not yet taken by the executive
  static constexpr std::size_t kTrackCapacity = 32;   // ids in flight (inbox, queue, running)
  static constexpr std::size_t kReportRing = 16;      // recent reports, for resending
  static constexpr std::size_t kDiscardedRing = 32;   // ids dropped unstarted after a failure
  static constexpr std::size_t kCancelRanges = 4;     // Cancels waiting for the executive
  // What on_link_event(LinkUp) queues after a session reset or a restore: the ResyncState,
  // the last reports, and the interrupted action's report with its ResyncState.
  static constexpr std::size_t kLinkUpBurst = 1 + kReportRing + 2;
  // Messages waiting for the session window. Bound (so queue_out never finds it full):
  // at any time  outbox + 2 x tracked actions (a report and a ResyncState each) + open
  // cancel ranges (a CancelConfirm each) + 1 (a request; at most one waits here) +
  // (kLinkUpBurst while a resync is due)  <=  kOutboxCapacity. Sending, finishing an action,
  // confirming a cancel or queueing the burst never raise that sum; a session reset empties
  // the outbox and the ranges, leaving at most 2 x kTrackCapacity + 1 + kLinkUpBurst; only a
  // delivered message raises it (an assign: +2; a cancel: +1), and ready_for_message() lets
  // the session deliver one only while the sum + 2 fits (back-pressure: the link holds the
  // rest unacknowledged). Hence the static_assert in the .cpp.
  static constexpr std::size_t kOutboxCapacity = 96;

  // An unanswered request is repeated after kRequestRetry_us, doubling up to
  // kRequestRetryMax_us (the planner may simply have nothing more yet).
  static constexpr std::uint64_t kRequestRetry_us = 300'000;     // [us]
  static constexpr std::uint64_t kRequestRetryMax_us = 4'800'000;  // [us]

  // `model_map` is the planner's map (not the truth): it gives each go-ahead the decision
  // point to stop at. Both must outlive the source. `log` may be null.
  LinkActionSource(const route::RouteMap& model_map, util::LogSink* log);
  void attach(link::LinkEndpoint& endpoint) { endpoint_ = &endpoint; }
  // The control host's estimate, sent in ResyncState after a planner restart.
  void set_present_report(const route::ExecReport& r) { present_ = r; }

  // Core memory (core_memory.hpp): the source keeps `image`'s action fields current and
  // writes it at every action start and end; the owner fills the present-state fields and
  // writes it every tick. Both must outlive the source.
  void attach_core(CoreStore& core, CoreImage& image) { core_ = &core; image_ = &image; }
  // After a restart, from the image the killed incarnation left: actions up to the last
  // one started are not run again, the last reports are sent again, and an action that
  // was running is reported as failed (FailReason::Interrupted) once the link is up.
  // Every field is checked first (restore_problem); an image that fails is not used at
  // all. ResumedInterrupted: the caller closes the running action in the truth log.
  RestoreResult restore(const CoreImage& image);
  // Why `image` cannot be restored here: core_image_problem, or a position off this map.
  std::optional<util::TextLine> restore_problem(const CoreImage& image) const;

  // ActionSource
  std::size_t request_actions(std::span<ActionItem> out) override;
  std::size_t poll_cancellations(std::span<std::uint16_t> out) override;
  void on_cancel_result(std::uint16_t id, bool cancelled) override;
  void on_action_started(std::uint16_t id) override;
  void on_action_finished(std::uint16_t id, const route::ExecReport& report) override;
  void on_action_discarded(std::uint16_t id) override;
  bool exhausted() const override { return false; }  // serves until the host is stopped

  // LinkListener
  void on_message(const link::AppMessage& m) override;
  void on_large_message(link::LargeKind, std::span<const std::uint8_t>) override {}
  void on_link_event(const link::LinkEvent& e) override;
  // Back-pressure (see kOutboxCapacity): room for what one more message may cause.
  bool ready_for_message() const override;

  // Sends what the outbox holds, as far as the session window allows; a message the
  // session refuses as invalid is dropped and counted (stats().unsendable). O(outbox).
  void pump(std::uint64_t now_us);
  const LinkSourceStats& stats() const { return stats_; }
  std::size_t inbox_size() const { return inbox_.size(); }

 private:
  struct Tracked {
    std::uint16_t id = 0;
    route::State from{};
    route::Action action = route::Action::Stop;
    bool used = false;
  };
  struct CancelRange {
    std::uint16_t first = 0;
    std::uint8_t count = 0;
    std::uint8_t settled = 0;
    std::uint8_t cancelled = 0;
    std::uint32_t asked_mask = 0;   // bit k: id first+k is waiting for the executive
    std::uint32_t done_mask = 0;    // bit k: settled
    bool used = false;
  };

  void log(const util::TextLine& t) const;
  void queue_out(const link::AppMessage& m);
  std::size_t committed_outbox() const;  // the left side of kOutboxCapacity's bound
  void keep_report(const link::ExecReportMsg& m);
  void save_core();
  void take_assign(const link::ActionAssignMsg& a);
  void take_cancel(const link::CancelMsg& c);
  void settle(CancelRange& r, unsigned k, bool cancelled);
  void finish_range_if_done(CancelRange& r);
  bool in_inbox_remove(std::uint16_t id);
  bool is_discarded(std::uint16_t id) const;
  void remember_discarded(std::uint16_t id);
  Tracked* track(std::uint16_t id);
  void untrack(std::uint16_t id);
  bool is_new_id(std::uint16_t id) const;
  // Queues the ResyncState for `where` (saturated, link::make_resync); counts it as
  // unsendable when no frame can carry it.
  void queue_resync(const route::ExecReport& where);

  const route::RouteMap& map_;
  util::LogSink* log_;
  link::LinkEndpoint* endpoint_ = nullptr;
  route::ExecReport present_{};
  std::uint64_t now_us_ = 0;

  util::FixedRing<ActionItem, kInboxCapacity> inbox_;
  std::array<Tracked, kTrackCapacity> tracked_{};
  util::FixedRing<link::ExecReportMsg, kReportRing> reports_;  // the newest, oldest first
  util::FixedRing<link::AppMessage, kOutboxCapacity> outbox_;
  util::FixedRing<std::uint16_t, kDiscardedRing> discarded_;   // the newest ids
  std::array<CancelRange, kCancelRanges> cancels_{};
  std::size_t requests_in_outbox_ = 0;  // 0 or 1: a request waits for the window

  bool have_id_ = false;
  std::uint16_t last_id_ = 0;          // newest action id received
  bool request_open_ = false;
  std::uint64_t request_sent_us_ = 0;
  std::uint64_t request_retry_us_ = kRequestRetry_us;
  bool resync_due_ = false;
  CoreStore* core_ = nullptr;
  CoreImage* image_ = nullptr;
  bool interrupted_due_ = false;       // report the action the last incarnation was running
  std::uint16_t interrupted_id_ = 0;
  route::Cell interrupted_from_{};
  bool have_stale_window_ = false;     // a failure was reported: ids just above it are stale
  std::uint16_t failed_id_ = 0;
  LinkSourceStats stats_;
};

}  // namespace rig::control
