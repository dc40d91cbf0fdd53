// InstantExecutive: the control host's executive reduced to its contract with the
// ActionSource, on the planner's SimExecutor world (tests/link_app_test,
// tests/slcan_kernel_test): each action runs at once at a step().
#pragma once

#include <deque>
#include <vector>

#include "control_host/action_source.hpp"
#include "planning_host/sim_executor.hpp"
#include "tests/action_source_support.hpp"

namespace rig::test_support {

// The control host's executive reduced to its contract with the ActionSource: a bounded
// queue, cancellations of what has not started, one action at a time, the rest of the
// queue discarded after a failure.
class InstantExecutive {
 public:
  InstantExecutive(control::ActionSource& source, planning::SimExecutor& world)
      : source_(source), world_(world) {
    present.last_decision_point = world.robot().cell();  // it starts on a decision point
    present.heading = world.robot().dir;
  }

  void step() {
    if (dead) return;
    serve_action_source(source_, queue_);
    if (queue_.empty()) return;
    const control::ActionItem a = queue_.front();
    queue_.pop_front();
    source_.on_action_started(a.id);
    executed.push_back(a.id);
    if (executed.size() == die_at_start) {  // SIGKILL while the action runs
      dead = true;
      killed_action = a;
      // Part of the way (a go-ahead: die_after_cells cells): what the executor knew then.
      if (die_after_cells > 0) present = world_.execute({a.id, a.from, a.action, a.to}, die_after_cells);
      return;
    }
    const route::ExecReport r = world_.execute({a.id, a.from, a.action, a.to});
    present = r;
    source_.on_action_finished(a.id, r);
    if (!r.ok) {
      for (const auto& d : queue_) source_.on_action_discarded(d.id);
      queue_.clear();
    }
  }
  std::vector<std::uint16_t> executed;
  std::size_t die_at_start = 0;  // 0: never
  int die_after_cells = 0;       // how far the killed action got
  bool dead = false;
  control::ActionItem killed_action{};
  route::ExecReport present{};   // the executor's own estimate (what a real one dead-reckons)

 private:
  control::ActionSource& source_;
  planning::SimExecutor& world_;
  std::deque<control::ActionItem> queue_;
};

}  // namespace rig::test_support
