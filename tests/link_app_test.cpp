// The application protocol of the rig over the link, end to end in one process: the
// planner behind PlannerLinkServer, the control host's LinkActionSource, two LinkEndpoints
// on the in-process bus with seeded faults, and an executor that runs each action on the
// planner's SimExecutor world at once. What the CAN tests do with real processes, here
// deterministic, fast, and over many seeds; including a planner killed and resumed from
// its journal.
#include <gtest/gtest.h>

#include <cstdio>
#include <deque>
#include <filesystem>
#include <memory>
#include <set>

#include "control_host/core_memory.hpp"
#include "control_host/link_action_source.hpp"
#include "link/inproc_bus.hpp"
#include "planning_host/link_server.hpp"
#include "planning_host/sim_executor.hpp"

namespace rig {
namespace {

route::RouteMap etl_map() {
  auto r = route::RouteMap::load(std::string(RIG_MAPS_DIR) + "/etl1975.map");
  return std::get<route::RouteMap>(std::move(r));
}

// The control host's executive reduced to its contract with the ActionSource: a bounded
// queue, cancellations of what has not started, one action at a time, the rest of the
// queue discarded after a failure.
class InstantExecutive {
 public:
  InstantExecutive(control::ActionSource& source, planning::SimExecutor& world)
      : source_(source), world_(world) {}

  void step() {
    if (dead) return;
    std::array<std::uint16_t, 8> cancel{};
    const std::size_t nc = source_.poll_cancellations(cancel);
    for (std::size_t i = 0; i < nc; ++i) {
      auto it = std::find_if(queue_.begin(), queue_.end(), [&](auto& a) { return a.id == cancel[i]; });
      const bool found = it != queue_.end();
      if (found) queue_.erase(it);
      source_.on_cancel_result(cancel[i], found);
    }
    if (queue_.size() < 2) {
      std::array<control::ActionItem, 8> in{};
      const std::size_t n = source_.request_actions(std::span(in).first(8 - queue_.size()));
      queue_.insert(queue_.end(), in.begin(), in.begin() + static_cast<long>(n));
    }
    if (queue_.empty()) return;
    const control::ActionItem a = queue_.front();
    queue_.pop_front();
    source_.on_action_started(a.id);
    executed.push_back(a.id);
    if (executed.size() == die_at_start) {  // SIGKILL while the action runs
      dead = true;
      return;
    }
    const route::ExecReport r = world_.execute({a.id, a.from, a.action, a.to});
    source_.on_action_finished(a.id, r);
    if (!r.ok) {
      for (const auto& d : queue_) source_.on_action_discarded(d.id);
      queue_.clear();
    }
  }
  std::vector<std::uint16_t> executed;
  std::size_t die_at_start = 0;  // 0: never
  bool dead = false;

 private:
  control::ActionSource& source_;
  planning::SimExecutor& world_;
  std::deque<control::ActionItem> queue_;
};

// One planning host incarnation: planner, journal, server, endpoint.
struct PlanningHost {
  PlanningHost(const route::RouteMap& map, link::FrameTransport& port, std::uint16_t epoch,
               const std::string& journal_path, route::State from, route::State to)
      : planner(map, planning::HistoryMap{}, planning::PlannerConfig{}, [] { return std::string("t"); }),
        server(planner, &journal, nullptr) {
    std::vector<planning::JournalEvent> replay;
    auto err = journal.open(journal_path, replay);
    EXPECT_FALSE(err) << *err;
    resumed = !replay.empty();
    err = server.begin(from, to, replay);
    EXPECT_FALSE(err) << *err;
    link::LinkConfig c;
    c.role = link::Role::Planner;
    c.local_epoch = epoch;
    endpoint = std::make_unique<link::LinkEndpoint>(port, server, c);
    server.attach(*endpoint);
  }
  planning::Planner planner;
  planning::PlanJournal journal;
  planning::PlannerLinkServer server;
  std::unique_ptr<link::LinkEndpoint> endpoint;
  bool resumed = false;
};

struct Outcome {
  bool goal = false;
  std::vector<std::uint16_t> executed;
  std::size_t failures = 0, reported = 0, restarts_seen = 0, stale_dropped = 0;
};

// Runs §3.1 with (7,9) blocked. kill_after_reports > 0: the planning host is dropped (as by
// SIGKILL: nothing flushed but its journal) after that many reports and a new one resumes.
Outcome run_section31(std::uint64_t seed, const link::BusFaults& faults, std::size_t kill_after_reports) {
  const route::RouteMap map = etl_map();
  const route::State from{3, 3, route::Dir::S}, to{15, 9, route::Dir::E};
  const std::string journal = (std::filesystem::temp_directory_path() /
                               ("rig_link_app_" + std::to_string(seed) + "_" +
                                std::to_string(kill_after_reports) + ".journal")).string();
  std::filesystem::remove(journal);
  link::InprocBus bus(seed, faults);
  link::FrameTransport& plan_port = bus.add_port();
  link::FrameTransport& ctrl_port = bus.add_port();

  planning::SimExecutor world(map, {{7, 9}}, from);
  control::LinkActionSource source(map, nullptr);
  link::LinkConfig cc;
  cc.role = link::Role::ControlHost;
  cc.local_epoch = 7;
  link::LinkEndpoint ctrl(ctrl_port, source, cc);
  source.attach(ctrl);
  InstantExecutive exec(source, world);

  auto host = std::make_unique<PlanningHost>(map, plan_port, 100, journal, from, to);
  bool killed = false;
  Outcome out;
  for (std::uint64_t now = 1000; now < 600'000'000; now += 1000) {  // 1 ms steps, 600 s cap
    bus.advance_to(now);
    link::CanFrame f;
    while (plan_port.receive(f)) host->endpoint->on_frame(f, now);
    while (ctrl_port.receive(f)) ctrl.on_frame(f, now);
    host->server.pump(now);
    source.pump(now);
    host->endpoint->poll(now);
    ctrl.poll(now);
    if (now % 20'000 == 0) exec.step();  // a 50 Hz executive
    if (!killed && kill_after_reports && host->server.stats().reports >= kill_after_reports) {
      killed = true;
      host.reset();
      host = std::make_unique<PlanningHost>(map, plan_port, 200, journal, from, to);
      EXPECT_TRUE(host->resumed);
    }
    if (host->server.finished()) {
      out.goal = host->planner.status() == planning::PlannerStatus::AtGoal;
      break;
    }
  }
  out.executed = exec.executed;
  for (const auto& e : host->planner.trace()) {
    if (e.type == planning::TraceType::Exec && !e.ok) ++out.failures;
    if (e.type == planning::TraceType::Exec) ++out.reported;
    if (std::getenv("RIG_DEBUG_TRACE")) std::fprintf(stderr, "[%llu] %s\n", static_cast<unsigned long long>(seed), planning::to_text(e).c_str());
  }
  out.restarts_seen = source.stats().reports_resent > 0 ? 1 : 0;
  out.stale_dropped = source.stats().stale_assigns;
  EXPECT_EQ(world.robot(), to) << "seed " << seed;
  std::filesystem::remove(journal);
  return out;
}

void expect_each_once_in_order(const Outcome& o, std::uint64_t seed) {
  const auto& ids = o.executed;
  EXPECT_EQ(ids.size(), o.reported) << "the planner took in a report for each action run, seed " << seed;
  std::set<std::uint16_t> seen(ids.begin(), ids.end());
  EXPECT_EQ(seen.size(), ids.size()) << "an action ran twice, seed " << seed;
  EXPECT_TRUE(std::is_sorted(ids.begin(), ids.end())) << "actions out of order, seed " << seed;
}

TEST(LinkApp, Section31ReachesTheGoalWithOneFailure) {
  const Outcome o = run_section31(1, {}, 0);
  EXPECT_TRUE(o.goal);
  EXPECT_EQ(o.failures, 1u);
  expect_each_once_in_order(o, 1);
  // go-ahead, turn-left, go-ahead (fails at (7,9)); then the re-planned route.
  ASSERT_GE(o.executed.size(), 4u);
  EXPECT_EQ(o.executed[2], 3);
}

TEST(LinkApp, ExactlyOnceUnderLossDuplicationReorderCorruption) {
  link::BusFaults f;
  f.drop = 0.2;
  f.duplicate = 0.05;
  f.reorder = 0.1;
  f.corrupt = 0.01;
  std::size_t stale = 0;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    const Outcome o = run_section31(seed, f, 0);
    stale += o.stale_dropped;
    EXPECT_TRUE(o.goal) << "seed " << seed;
    EXPECT_EQ(o.failures, 1u) << "seed " << seed;
    expect_each_once_in_order(o, seed);
  }
  // Some seeds deliver an action planned before the failure only after it (a lost and
  // resent ActionAssign): that is the race link::kFailureIdGap exists for.
  EXPECT_GT(stale, 0u);
}

TEST(LinkApp, PlannerKilledAndResumedFromItsJournal) {
  link::BusFaults f;
  f.drop = 0.1;
  f.duplicate = 0.05;
  for (std::size_t kill_after : {1u, 3u, 4u, 6u, 9u}) {
    const Outcome o = run_section31(kill_after, f, kill_after);
    EXPECT_TRUE(o.goal) << "killed after " << kill_after << " reports";
    EXPECT_EQ(o.restarts_seen, 1u) << "the control host resent its reports to the new planner";
    EXPECT_EQ(o.failures, 1u) << "killed after " << kill_after;
    expect_each_once_in_order(o, kill_after);
  }
}

// The control host killed while an action runs, started again from its core memory: the
// running action is reported interrupted, nothing it had started runs again, the planner
// re-plans from the estimate and the robot reaches the goal.
TEST(LinkApp, ControlHostKilledMidActionResumesFromCoreMemory) {
  for (std::size_t die_at : {1u, 2u, 5u, 8u}) {
    SCOPED_TRACE("killed at the start of action " + std::to_string(die_at));
    const route::RouteMap map = etl_map();
    const route::State from{3, 3, route::Dir::S}, to{15, 9, route::Dir::E};
    const auto dir = std::filesystem::temp_directory_path();
    const std::string journal = (dir / "rig_app_ctrl.journal").string();
    const std::string core_path = (dir / "rig_app_ctrl.core").string();
    std::filesystem::remove(journal);
    std::filesystem::remove(core_path);
    link::InprocBus bus(die_at, {});
    link::FrameTransport& plan_port = bus.add_port();
    link::FrameTransport& ctrl_port = bus.add_port();
    planning::SimExecutor world(map, {{7, 9}}, from);
    PlanningHost host(map, plan_port, 100, journal, from, to);

    struct ControlHost {
      ControlHost(const route::RouteMap& map, link::FrameTransport& port, std::uint16_t epoch,
                  const std::string& core_path, planning::SimExecutor& world)
          : source(map, nullptr), exec(source, world) {
        std::optional<control::CoreImage> previous;
        EXPECT_FALSE(core.open(core_path, &previous));
        source.attach_core(core, image);
        if (previous) was_running = source.restore(*previous);
        link::LinkConfig c;
        c.role = link::Role::ControlHost;
        c.local_epoch = epoch;
        endpoint = std::make_unique<link::LinkEndpoint>(port, source, c);
        source.attach(*endpoint);
      }
      control::CoreMemory core;
      control::CoreImage image;
      control::LinkActionSource source;
      InstantExecutive exec;
      std::unique_ptr<link::LinkEndpoint> endpoint;
      bool was_running = false;
    };
    auto ctrl = std::make_unique<ControlHost>(map, ctrl_port, 7, core_path, world);
    ctrl->exec.die_at_start = die_at;
    std::vector<std::uint16_t> executed;
    bool restarted = false;
    for (std::uint64_t now = 1000; now < 600'000'000 && !host.server.finished(); now += 1000) {
      bus.advance_to(now);
      link::CanFrame f;
      while (plan_port.receive(f)) host.endpoint->on_frame(f, now);
      while (ctrl_port.receive(f)) ctrl->endpoint->on_frame(f, now);
      host.server.pump(now);
      ctrl->source.pump(now);
      host.endpoint->poll(now);
      ctrl->endpoint->poll(now);
      if (now % 20'000 == 0) ctrl->exec.step();
      // What the control host's loop writes each tick: where the robot stands.
      const route::State w = world.robot();
      ctrl->image.dp_x = w.x;
      ctrl->image.dp_y = w.y;
      ctrl->image.heading = static_cast<std::uint8_t>(w.dir);
      ctrl->image.distance_since_dp_m = 0;
      if (ctrl->exec.dead && !restarted) {
        restarted = true;
        ctrl->core.write(ctrl->image);
        executed = ctrl->exec.executed;
        ctrl.reset();  // nothing of it survives but the core memory file
        now += 2'000'000;  // down for 2 s: the planner sees the link go down
        ctrl = std::make_unique<ControlHost>(map, ctrl_port, 9, core_path, world);
        EXPECT_TRUE(ctrl->was_running);
      }
    }
    executed.insert(executed.end(), ctrl->exec.executed.begin(), ctrl->exec.executed.end());
    EXPECT_TRUE(restarted);
    EXPECT_EQ(host.planner.status(), planning::PlannerStatus::AtGoal);
    EXPECT_EQ(world.robot(), to);
    std::set<std::uint16_t> once(executed.begin(), executed.end());
    EXPECT_EQ(once.size(), executed.size()) << "an action started twice";
    std::size_t interrupted = 0, reports = 0;
    for (const auto& e : host.planner.trace()) {
      if (std::getenv("RIG_DEBUG_TRACE")) std::fprintf(stderr, "[%zu] %s\n", die_at, planning::to_text(e).c_str());
      if (e.type == planning::TraceType::Exec) {
        ++reports;
        if (e.report.reason == route::FailReason::Interrupted) ++interrupted;
      }
    }
    EXPECT_EQ(interrupted, 1u);
    EXPECT_EQ(reports, executed.size()) << "every action started got exactly one report";
    std::filesystem::remove(journal);
    std::filesystem::remove(core_path);
  }
}

TEST(Journal, LinesRoundTrip) {
  using K = planning::JournalEvent::Kind;
  std::vector<planning::JournalEvent> events = {
      {.kind = K::Start, .present = {3, 3, route::Dir::S}, .goal = {15, 9, route::Dir::E}},
      {.kind = K::History, .text = "blocked 7 9 from=3,9,E along=2..4 reason=obstacle distance_m=1.4 when=x source=exec"},
      {.kind = K::Request, .n = 8},
      {.kind = K::Report, .n = 3,
       .report = {.ok = false, .reason = route::FailReason::Obstacle, .last_decision_point = {3, 9},
                  .heading = route::Dir::E, .distance_since_dp_m = 1.25}},
      {.kind = K::Cancelled, .n = 4},
  };
  for (const auto& e : events) {
    std::string why;
    const auto back = planning::parse_journal_line(planning::to_line(e), &why);
    ASSERT_TRUE(back) << planning::to_line(e) << ": " << why;
    EXPECT_EQ(planning::to_line(*back), planning::to_line(e));
  }
}

TEST(Journal, MalformedLinesAreNamed) {
  std::string why;
  EXPECT_FALSE(planning::parse_journal_line("report 3 sideways 1 2 E 0", &why));
  EXPECT_NE(why.find("sideways"), std::string::npos) << why;
  EXPECT_FALSE(planning::parse_journal_line("teleport 1", &why));
  EXPECT_NE(why.find("teleport"), std::string::npos) << why;
  EXPECT_FALSE(planning::parse_journal_line("request 3 4", &why));
}

TEST(Journal, TornLastLineIsDroppedAndABadHeaderIsAnError) {
  const auto dir = std::filesystem::temp_directory_path();
  const std::string path = (dir / "rig_torn.journal").string();
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs("rig-plan-journal 1\nstart 3,3,S 15,9,E\nrequest 8\nrepo", f);
    std::fclose(f);
  }
  planning::PlanJournal j;
  std::vector<planning::JournalEvent> events;
  EXPECT_FALSE(j.open(path, events));
  EXPECT_EQ(events.size(), 2u);
  const std::string bad = (dir / "rig_bad.journal").string();
  {
    std::FILE* f = std::fopen(bad.c_str(), "w");
    std::fputs("something else\n", f);
    std::fclose(f);
  }
  planning::PlanJournal j2;
  const auto err = j2.open(bad, events);
  ASSERT_TRUE(err);
  EXPECT_NE(err->find(bad + ":1:"), std::string::npos) << *err;
  std::filesystem::remove(path);
  std::filesystem::remove(bad);
}

}  // namespace
}  // namespace rig
