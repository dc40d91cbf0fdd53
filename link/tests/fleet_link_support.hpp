// What FleetLink's tests share (link/tests/fleet_link_test, tests/fleet_link_can_test):
// messages numbered by their action id, a listener that records the numbers and events.
#pragma once

#include <span>
#include <vector>

#include "link/messages.hpp"
#include "link/session.hpp"

namespace rig::link::fleet_test {

inline int number_of(const AppMessage& m) {
  if (const auto* a = std::get_if<ActionAssignMsg>(&m)) return a->action_id;
  if (const auto* r = std::get_if<ExecReportMsg>(&m)) return r->action_id;
  return -1;
}

struct Recorder final : LinkListener {
  std::vector<int> got;
  std::vector<LinkEvent> events;
  void on_message(const AppMessage& m) override { got.push_back(number_of(m)); }
  void on_large_message(LargeKind, std::span<const std::uint8_t>) override {}
  void on_link_event(const LinkEvent& e) override { events.push_back(e); }
  std::size_t count(LinkEvent::Kind k) const {
    std::size_t n = 0;
    for (const auto& e : events) n += e.kind == k;
    return n;
  }
  bool only_link_up() const { return events.size() == 1 && events[0].kind == LinkEvent::Kind::LinkUp; }
};

inline std::vector<int> range(int from, int count) {
  std::vector<int> v;
  for (int i = 0; i < count; ++i) v.push_back(from + i);
  return v;
}

}  // namespace rig::link::fleet_test
