#include "planning_host/fleet/lns_repair.hpp"

#include <algorithm>
#include <chrono>
#include <iterator>
#include <set>

#include "route/map_generator.hpp"

namespace rig::planning::fleet {

namespace {

constexpr std::size_t kNeighbourhoods[] = {4, 8, 12};  // robots re-planned per round
constexpr Tick kHorizonSlack = 64;  // [tick] beyond the plan's makespan, and beyond its own arrival, a re-plan may use

std::size_t draw(route::SplitMix64& rng, std::size_t n) { return static_cast<std::size_t>(rng.below(static_cast<int>(n))); }

class Lns {
 public:
  Lns(SpaceTimeSearch& search, const std::vector<RobotTask>& tasks, FleetPlan& plan, const FleetOptions& options)
      : search_(search), tasks_(tasks), plan_(plan), rng_(options.seed ^ 0x6c6e73u) {
    const ReservationTable none(search.model().width(), search.model().height());
    horizon_ = plan.makespan() + kHorizonSlack;
    for (const RobotTask& t : tasks) {
      const auto alone = search.plan(t.start, t.goal, none, horizon_);
      lone_.push_back(alone ? alone->arrival() : 0);
      std::set<std::pair<int, int>> cells;
      if (alone)
        for (const Step& s : alone->steps) for_each_held_cell(s, [&](route::Cell c) { cells.insert({c.x, c.y}); });
      lone_cells_.push_back(std::move(cells));
    }
  }

  // One round; true when it lowered the cost. `targeted`: neighbourhood (a), else (b).
  bool round(bool targeted);
  bool optimal() const {
    for (std::size_t r = 0; r < lone_.size(); ++r)
      if (plan_.robots[r].arrival() > lone_[r]) return false;
    return true;
  }

 private:
  std::vector<int> neighbourhood(bool targeted);
  bool touches(const RobotPlan& p, const std::set<std::pair<int, int>>& cells) const {
    for (const Step& s : p.steps) {
      bool hit = false;
      for_each_held_cell(s, [&](route::Cell c) { hit = hit || cells.count({c.x, c.y}) > 0; });
      if (hit) return true;
    }
    return cells.count({p.final_state().x, p.final_state().y}) > 0;
  }

  SpaceTimeSearch& search_;
  const std::vector<RobotTask>& tasks_;
  FleetPlan& plan_;
  route::SplitMix64 rng_;
  Tick horizon_ = 0;
  std::vector<Tick> lone_;  // [tick] each robot's lone arrival
  std::vector<std::set<std::pair<int, int>>> lone_cells_;  // (x, y) of each lone route
};

std::vector<int> Lns::neighbourhood(bool targeted) {
  const std::size_t n = tasks_.size();
  // Sizes vary round by round (adaptive LNS draws them too): small ones are cheap, large
  // ones undo detours that several robots share.
  const std::size_t k = std::min(kNeighbourhoods[draw(rng_, std::size(kNeighbourhoods))], n);
  std::vector<int> chosen;
  auto add = [&](int r) {
    if (chosen.size() < k && std::find(chosen.begin(), chosen.end(), r) == chosen.end()) chosen.push_back(r);
  };
  if (targeted) {
    Tick total = 0;
    for (std::size_t r = 0; r < n; ++r) total += plan_.robots[r].arrival() - lone_[r];
    if (total > 0) {
      Tick pick = static_cast<Tick>(rng_.below(total));
      std::size_t late = 0;
      for (Tick d; pick >= (d = plan_.robots[late].arrival() - lone_[late]); ++late) pick -= d;
      add(static_cast<int>(late));
      std::vector<int> in_way;
      for (std::size_t r = 0; r < n; ++r)
        if (r != late && touches(plan_.robots[r], lone_cells_[late])) in_way.push_back(static_cast<int>(r));
      while (!in_way.empty() && chosen.size() < k) {
        const std::size_t i = draw(rng_, in_way.size());
        add(in_way[i]);
        in_way.erase(in_way.begin() + static_cast<std::ptrdiff_t>(i));
      }
    }
  }
  while (chosen.size() < k) add(static_cast<int>(draw(rng_, n)));
  return chosen;
}

bool Lns::round(bool targeted) {
  std::vector<int> chosen = neighbourhood(targeted);
  for (std::size_t i = chosen.size(); i > 1; --i) std::swap(chosen[i - 1], chosen[draw(rng_, i)]);
  ReservationTable table(search_.model().width(), search_.model().height());
  for (std::size_t r = 0; r < plan_.robots.size(); ++r)
    if (std::find(chosen.begin(), chosen.end(), static_cast<int>(r)) == chosen.end()) table.hold_plan(plan_.robots[r]);
  std::vector<RobotPlan> replanned;
  Tick before = 0, after = 0;
  // Those not yet re-planned stand on their starts at tick 0 (held first: nothing merges
  // into a tick-0 interval, so each can be released for its own robot).
  for (int r : chosen) table.hold(tasks_[static_cast<std::size_t>(r)].start.cell(), 0, 0);
  for (std::size_t i = 0; i < chosen.size(); ++i) {
    const RobotTask& t = tasks_[static_cast<std::size_t>(chosen[i])];
    table.release(t.start.cell(), 0, 0);
    // A robot re-planned much later than it arrived now cannot pay off in a round meant
    // to lower the sum; bounding its search there ends failing searches early.
    const Tick old_arrival = plan_.robots[static_cast<std::size_t>(chosen[i])].arrival();
    auto p = search_.plan(t.start, t.goal, table, std::min(horizon_, old_arrival + kHorizonSlack));
    if (!p) return false;
    table.hold_plan(*p);
    before += plan_.robots[static_cast<std::size_t>(chosen[i])].arrival();
    after += p->arrival();
    replanned.push_back(std::move(*p));
  }
  if (after >= before) return false;
  for (std::size_t i = 0; i < chosen.size(); ++i) plan_.robots[static_cast<std::size_t>(chosen[i])] = std::move(replanned[i]);
  return true;
}

}  // namespace

RepairOutcome repair_by_lns(SpaceTimeSearch& search, const std::vector<RobotTask>& tasks, FleetPlan& plan,
                            const FleetOptions& options) {
  RepairOutcome out;
  if (tasks.size() < 2 || options.repair_rounds <= 0) return out;
  const auto t0 = std::chrono::steady_clock::now();
  Lns lns(search, tasks, plan, options);
  for (; out.rounds < options.repair_rounds && !lns.optimal(); ++out.rounds) {
    if (options.repair_time_ms > 0 &&
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() > options.repair_time_ms)
      break;
    if (lns.round(out.rounds % 2 == 0)) ++out.accepted;
  }
  return out;
}

}  // namespace rig::planning::fleet
