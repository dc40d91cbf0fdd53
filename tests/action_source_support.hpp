// What the tests' stand-in executives share (tests/link_app_test, planning_host/fleet/tests/
// fleet_serve_test): the executive's side of the ActionSource contract between actions —
// cancellations of what has not started, then topping the queue up.
#pragma once

#include <algorithm>
#include <array>
#include <deque>
#include <span>

#include "control_host/action_source.hpp"

namespace rig::test_support {

// Answers every cancellation the source asks for (found = the action was still queued and
// is dropped), then asks for more actions while fewer than 2 are queued (up to 8 in all).
inline void serve_action_source(control::ActionSource& source, std::deque<control::ActionItem>& queue) {
  std::array<std::uint16_t, 8> cancel{};
  const std::size_t nc = source.poll_cancellations(cancel);
  for (std::size_t i = 0; i < nc; ++i) {
    auto it = std::find_if(queue.begin(), queue.end(), [&](auto& a) { return a.id == cancel[i]; });
    const bool found = it != queue.end();
    if (found) queue.erase(it);
    source.on_cancel_result(cancel[i], found);
  }
  if (queue.size() < 2) {
    std::array<control::ActionItem, 8> in{};
    const std::size_t n = source.request_actions(std::span(in).first(8 - queue.size()));
    queue.insert(queue.end(), in.begin(), in.begin() + static_cast<long>(n));
  }
}

}  // namespace rig::test_support
