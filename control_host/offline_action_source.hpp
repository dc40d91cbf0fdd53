// OfflineActionSource: a fixed list of actions (control_host run --actions ...), turned
// into (from, to) pairs by walking them on the model map from the start state, as the
// planner's SIM would. Stops handing out actions after the first failure.
//
// Memory: all vectors are sized in the constructor; the tick-time calls never allocate.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "control_host/action_source.hpp"
#include "route/route_map.hpp"

namespace rig::control {

struct ActionOutcome {
  std::uint16_t id = 0;
  route::Action action = route::Action::Stop;
  route::State from, to;
  route::ExecReport report;
};

class OfflineActionSource final : public ActionSource {
 public:
  // Walks `actions` from `start` on `map`. nullopt with *error ("action 3 (go-ahead) from
  // S(3,9,E): no route ahead on the map") when the list cannot be walked.
  static std::optional<OfflineActionSource> build(const route::RouteMap& map, route::State start,
                                                  const std::vector<route::Action>& actions,
                                                  std::string* error);

  std::size_t request_actions(std::span<ActionItem> out) override;
  void on_action_started(std::uint16_t id) override;
  void on_action_finished(std::uint16_t id, const route::ExecReport& report) override;
  void on_action_discarded(std::uint16_t id) override;
  bool exhausted() const override { return failed_ || next_ >= items_.size(); }

  const std::vector<ActionItem>& items() const { return items_; }
  const std::vector<ActionOutcome>& outcomes() const { return outcomes_; }
  const std::vector<std::uint16_t>& started_ids() const { return started_; }
  std::size_t discarded() const { return discarded_; }

 private:
  std::vector<ActionItem> items_;
  std::vector<ActionOutcome> outcomes_;
  std::vector<std::uint16_t> started_;
  std::size_t next_ = 0;
  std::size_t discarded_ = 0;
  bool failed_ = false;
};

}  // namespace rig::control
