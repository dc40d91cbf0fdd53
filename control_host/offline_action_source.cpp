#include "control_host/offline_action_source.hpp"

namespace rig::control {

std::optional<OfflineActionSource> OfflineActionSource::build(const route::RouteMap& map,
                                                              route::State start,
                                                              const std::vector<route::Action>& actions,
                                                              std::string* error) {
  if (!map.is_route(start.cell())) {
    if (error) *error = "start " + route::to_string(start) + " is not on a route of the map";
    return std::nullopt;
  }
  if (actions.size() > 0xFFFE) {
    if (error) *error = "more than 65534 actions";
    return std::nullopt;
  }
  OfflineActionSource src;
  src.items_.reserve(actions.size());
  src.outcomes_.reserve(actions.size());
  src.started_.reserve(actions.size());
  route::State s = start;
  for (std::size_t i = 0; i < actions.size(); ++i) {
    ActionItem item;
    item.id = static_cast<std::uint16_t>(i + 1);
    item.action = actions[i];
    item.from = s;
    switch (actions[i]) {
      case route::Action::GoAhead: {
        const auto leg = map.next_decision_point(s);
        if (!leg) {
          if (error)
            *error = "action " + std::to_string(i + 1) + " (go-ahead) from " + route::to_string(s) +
                     ": no route ahead on the map";
          return std::nullopt;
        }
        s = {leg->end.x, leg->end.y, s.dir};
        break;
      }
      case route::Action::TurnLeft: s.dir = route::turn_left(s.dir); break;
      case route::Action::TurnRight: s.dir = route::turn_right(s.dir); break;
      case route::Action::TurnAround: s.dir = route::turn_around(s.dir); break;
      case route::Action::Stop: break;
    }
    item.to = s;
    src.items_.push_back(item);
  }
  return src;
}

std::size_t OfflineActionSource::request_actions(std::span<ActionItem> out) {
  std::size_t n = 0;
  while (!exhausted() && n < out.size()) out[n++] = items_[next_++];
  return n;
}

void OfflineActionSource::on_action_started(std::uint16_t id) {
  if (started_.size() < started_.capacity()) started_.push_back(id);
}

void OfflineActionSource::on_action_finished(std::uint16_t id, const route::ExecReport& report) {
  if (!report.ok) failed_ = true;
  if (id == 0 || id > items_.size() || outcomes_.size() >= outcomes_.capacity()) return;
  const ActionItem& item = items_[id - 1u];
  outcomes_.push_back({id, item.action, item.from, item.to, report});
}

void OfflineActionSource::on_action_discarded(std::uint16_t /*id*/) { ++discarded_; }

}  // namespace rig::control
