// ConsoleView: what the console shows, as JSON messages (the page's protocol; README.md
// of this folder lists the message types). Runs on the planner's thread: update() reads
// the planner, the link server and the endpoint between loop steps and publishes
//   {"type":"event", ...}     each new trace event (planning_host/TRACE.md), at once;
//   {"type":"snapshot", ...}  the whole state, when anything changed, at most every
//                             `min_interval_us` (and at least every second: link rates).
// The welcome message ({"type":"map", ...}) is the map's routes and decision points.
// Cost per update: O(new trace events) + a snapshot of O(DEQ_P top + DEQ_E + history).
#pragma once

#include <cstdint>
#include <deque>
#include <string>

#include "link/session.hpp"
#include "planning_host/console/console_hub.hpp"
#include "planning_host/console/truth_tail.hpp"
#include "planning_host/link_server.hpp"
#include "planning_host/planner.hpp"

namespace rig::planning {

std::string map_message(const route::RouteMap& map);
// {"type":"answer", "command", "accepted", "text"}: the planner's answer, for every client.
std::string answer_message(const OperatorCommand& c, bool accepted, const std::string& text);

// When a snapshot goes out: something changed and `min_interval_us` has passed since the
// last, or a second has passed (link rates).
class SnapshotPacer {
 public:
  explicit SnapshotPacer(std::uint64_t min_interval_us) : min_interval_us_(min_interval_us) {}
  bool due(bool dirty, std::uint64_t now_us) const;
  void sent(std::uint64_t now_us) { last_us_ = now_us; }

 private:
  std::uint64_t min_interval_us_;
  std::uint64_t last_us_ = 0;
};

class ConsoleView {
 public:
  explicit ConsoleView(std::uint64_t min_interval_us = 50'000) : pacer_(min_interval_us) {}
  // `endpoint` may be null (no link yet). Publishes into `hub`.
  void update(const Planner& planner, const PlannerLinkServer& server, const link::Session* endpoint,
              std::uint64_t now_us, ConsoleHub& hub);
  // update() in two halves, for a view that publishes several robots' snapshots as one
  // (planning_host/fleet/fleet_console.hpp): observe() publishes the new trace events and
  // says whether anything changed since the last snapshot; published() notes one went out.
  bool observe(const Planner& planner, const PlannerLinkServer& server, const link::Session* endpoint,
               std::uint64_t now_us, ConsoleHub& hub);
  void published() { dirty_ = false; }
  // A fleet's robot: its events carry "robot": NAME.
  void set_robot(std::string name) { robot_ = std::move(name); }
  // What the robot offers of the simulator's truth (TruthTail): its pose, shown as
  // "truth", and the real world's edits, shown as the "world" panel.
  void set_truth(TruthOffer truth) {
    if (truth != truth_) dirty_ = true;
    truth_ = std::move(truth);
  }
  // The snapshot as update() would publish it now (tests, `status`).
  std::string snapshot(const Planner& planner, const PlannerLinkServer& server, const link::Session* endpoint,
                       const HubStats& hub, std::uint64_t now_us) const;

 private:
  struct Recent {
    std::uint32_t id = 0;
    route::State state{}, target{};
    route::Action action{};
    std::string status;  // done, failed, cancelled
  };
  void take_events(const Planner& planner, ConsoleHub& hub);
  void note_rates(const link::Session* endpoint, std::uint64_t now_us);

  SnapshotPacer pacer_;
  std::string robot_;  // empty: the one robot of `planning_host serve`
  std::size_t events_seen_ = 0;
  bool dirty_ = true;
  std::deque<Recent> recent_;  // finished DEQ_E entries, newest last, bounded
  std::deque<std::pair<std::uint32_t, route::State>> targets_;  // id -> planned target, from transfers (bounded)
  TruthOffer truth_;
  std::optional<TraceEvent> estimate_;  // the last failure's S(?,y,d), until an action succeeds
  // frames/s over the last second
  std::uint64_t rate_t_us_ = 0, rate_sent_ = 0, rate_received_ = 0;
  double fps_sent_ = 0, fps_received_ = 0;
  std::string last_key_;  // counters the last snapshot showed that no trace event marks (sends, pause, link)
};

}  // namespace rig::planning
