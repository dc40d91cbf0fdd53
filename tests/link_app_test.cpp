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
#include "tests/instant_executive.hpp"
#include "planning_host/link_server.hpp"
#include "planning_host/sim_executor.hpp"

namespace rig {
namespace {

route::RouteMap etl_map() {
  auto r = route::RouteMap::load(std::string(RIG_MAPS_DIR) + "/etl1975.map");
  return std::get<route::RouteMap>(std::move(r));
}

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

// One control host incarnation: its core memory, action source, executive and endpoint;
// started from the core memory file if it holds an image.
struct ControlHost {
  ControlHost(const route::RouteMap& map, link::FrameTransport& port, std::uint16_t epoch,
              const std::string& core_path, planning::SimExecutor& world)
      : source(map, nullptr), exec(source, world) {
    std::optional<control::CoreImage> previous;
    EXPECT_FALSE(core.open(core_path, &previous));
    source.attach_core(core, image);
    if (previous) {
      const control::RestoreResult r = source.restore(*previous);
      was_running = r == control::RestoreResult::ResumedInterrupted;
      if (r != control::RestoreResult::Rejected)  // the executive resumes its estimate too
        exec.present = {.ok = true, .reason = route::FailReason::None,
                        .last_decision_point = {previous->dp_x, previous->dp_y},
                        .heading = static_cast<route::Dir>(previous->heading),
                        .distance_since_dp_m = previous->distance_since_dp_m,
                        .position_trusted = (previous->flags & control::CoreImage::kFlagPositionUntrusted) == 0};
    }
    link::LinkConfig c;
    c.role = link::Role::ControlHost;
    c.local_epoch = epoch;
    endpoint = std::make_unique<link::LinkEndpoint>(port, source, c);
    source.attach(*endpoint);
  }
  control::CoreMemory core;
  control::CoreImage image;
  control::LinkActionSource source;
  test_support::InstantExecutive exec;
  std::unique_ptr<link::LinkEndpoint> endpoint;
  bool was_running = false;
};

// What the control host's loop writes into core memory each tick: its own estimate (the
// executor's last report), never the simulator's truth.
void write_present(ControlHost& c) {
  const route::ExecReport& p = c.exec.present;
  c.image.dp_x = p.last_decision_point.x;
  c.image.dp_y = p.last_decision_point.y;
  c.image.heading = static_cast<std::uint8_t>(p.heading);
  c.image.distance_since_dp_m = p.distance_since_dp_m;
  c.image.flags = p.position_trusted ? 0 : control::CoreImage::kFlagPositionUntrusted;
}

struct Outcome {
  bool goal = false;
  std::vector<std::uint16_t> executed;
  std::size_t failures = 0, reported = 0, restarts_seen = 0, stale_dropped = 0;
  // settle: at the goal, the planner goes on until the control host has asked for more.
  bool asked_when_finished = false;         // asked_since_last_report() at finished()
  std::uint64_t asked_after_us = 0;         // how long after finished() it asked [us, simulated]
  std::size_t ctrl_unacked_at_the_end = 0;  // control host frames unacknowledged when the planner left
  std::uint64_t ctrl_retransmitted = 0;
};

// Runs §3.1 with (7,9) blocked. kill_after_reports > 0: the planning host is dropped (as by
// SIGKILL: nothing flushed but its journal) after that many reports and a new one resumes.
Outcome run_section31(std::uint64_t seed, const link::BusFaults& faults, std::size_t kill_after_reports,
                      bool settle = false) {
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
  test_support::InstantExecutive exec(source, world);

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
    if (host->server.finished() && !out.goal) {
      out.goal = host->planner.status() == planning::PlannerStatus::AtGoal;
      out.asked_when_finished = host->server.asked_since_last_report();
      out.asked_after_us = now;
      if (!settle) break;
    }
    // As serve: once the control host has asked, 300 ms for the last Acks, then leave.
    if (settle && out.goal && host->server.asked_since_last_report() && out.asked_after_us < now) {
      out.asked_after_us = now - out.asked_after_us;
      for (const std::uint64_t end = now + 300'000; now < end; now += 1000) {
        bus.advance_to(now);
        while (plan_port.receive(f)) host->endpoint->on_frame(f, now);
        while (ctrl_port.receive(f)) ctrl.on_frame(f, now);
        host->endpoint->poll(now);
        ctrl.poll(now);
      }
      out.ctrl_unacked_at_the_end = link::kTxWindow - ctrl.tx_free_slots();
      break;
    }
  }
  out.ctrl_retransmitted = ctrl.counters().frames_retransmitted;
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

// The end of a run (serve's settle): the final report finishes the run before the control
// host's request for more is in; a planner that left then would leave that request
// unacknowledged, repeated to nobody. Waiting for asked_since_last_report() leaves
// nothing unacknowledged and nothing repeated.
TEST(LinkApp, AtTheGoalThePlannerWaitsForTheControlHostsLastRequest) {
  const Outcome o = run_section31(1, {}, 0, true);
  ASSERT_TRUE(o.goal);
  EXPECT_FALSE(o.asked_when_finished) << "the request came before the last report";
  EXPECT_GT(o.asked_after_us, 0u) << "the planner never saw the control host ask after the goal";
  EXPECT_LT(o.asked_after_us, 1'000'000u);
  EXPECT_EQ(o.ctrl_unacked_at_the_end, 0u);
  EXPECT_EQ(o.ctrl_retransmitted, 0u) << "a fault-free run";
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
      write_present(*ctrl);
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

// Issue 16: the control host killed while driving back west after the turn-around at
// (6,9) in front of the obstacle. The path since the decision point (3,9) is longer than
// the displacement from it (east 3 cells, then west); the resumed estimate must be where
// the simulator's truth has the robot, and nothing but the real obstacle may be written
// into the history map.
TEST(LinkApp, ControlHostKilledDrivingBackAfterATurnAroundResumesWhereTheRobotIs) {
  for (int cells : {1, 2}) {
    SCOPED_TRACE("killed " + std::to_string(cells) + " cell(s) west of the turn-around");
    const route::RouteMap map = etl_map();
    const route::State from{3, 3, route::Dir::S}, to{15, 9, route::Dir::E};
    const auto dir = std::filesystem::temp_directory_path();
    const std::string journal = (dir / "rig_app_back.journal").string();
    const std::string core_path = (dir / "rig_app_back.core").string();
    std::filesystem::remove(journal);
    std::filesystem::remove(core_path);
    link::BusFaults faults;
    faults.drop = 0.1;
    faults.duplicate = 0.05;
    link::InprocBus bus(11, faults);
    link::FrameTransport& plan_port = bus.add_port();
    link::FrameTransport& ctrl_port = bus.add_port();
    planning::SimExecutor world(map, {{7, 9}}, from);
    PlanningHost host(map, plan_port, 100, journal, from, to);
    auto ctrl = std::make_unique<ControlHost>(map, ctrl_port, 7, core_path, world);
    // go-ahead, turn-left, go-ahead (fails at (7,9)), turn-around, go-ahead west: killed.
    ctrl->exec.die_at_start = 5;
    ctrl->exec.die_after_cells = cells;
    std::optional<route::State> truth_at_kill;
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
      write_present(*ctrl);
      if (ctrl->exec.dead && !truth_at_kill) {
        truth_at_kill = world.robot();
        ASSERT_EQ(ctrl->exec.killed_action.action, route::Action::GoAhead);
        ASSERT_EQ(ctrl->exec.killed_action.from, (route::State{6, 9, route::Dir::W}))
            << "the kill must fall on the way back after the turn-around";
        ASSERT_EQ(*truth_at_kill, (route::State{6 - cells, 9, route::Dir::W}));
        ctrl->core.write(ctrl->image);
        ctrl.reset();
        now += 2'000'000;
        ctrl = std::make_unique<ControlHost>(map, ctrl_port, 9, core_path, world);
        EXPECT_TRUE(ctrl->was_running);
      }
    }
    ASSERT_TRUE(truth_at_kill);
    EXPECT_EQ(host.planner.status(), planning::PlannerStatus::AtGoal) << host.planner.unreachable_reason();
    EXPECT_EQ(world.robot(), to);
    // The estimate the planner made from the interrupted report, against the truth.
    bool after_interrupt = false, checked = false;
    for (const auto& e : host.planner.trace()) {
      if (std::getenv("RIG_DEBUG_TRACE")) std::fprintf(stderr, "[back %d] %s\n", cells, planning::to_text(e).c_str());
      if (e.type == planning::TraceType::Exec)
        after_interrupt = !e.ok && e.report.reason == route::FailReason::Interrupted;
      if (e.type == planning::TraceType::Estimate && after_interrupt && !checked) {
        checked = true;
        const planning::StateEstimate& est = *e.estimate;
        EXPECT_TRUE(est.trusted);
        EXPECT_EQ(est.best(), *truth_at_kill) << est.to_string();
        const route::State lo = est.at(est.along_lo), hi = est.at(est.along_hi);
        EXPECT_TRUE(std::min(lo.x, hi.x) <= truth_at_kill->x && truth_at_kill->x <= std::max(lo.x, hi.x))
            << est.to_string();
      }
    }
    EXPECT_TRUE(checked) << "the planner made an estimate from the interrupted report";
    std::vector<std::pair<int, int>> findings;
    for (const auto& h : host.planner.history().entries()) findings.emplace_back(h.cell.x, h.cell.y);
    EXPECT_EQ(findings, (std::vector<std::pair<int, int>>{{7, 9}})) << "a false finding was recorded";
    std::filesystem::remove(journal);
    std::filesystem::remove(core_path);
  }
}

// Fuzz finding: a checksummed core image whose fields are out of range was trusted field
// by field; a position outside the wire range then produced a message the session refuses,
// and the outbox stopped at it for good. Now the image is rejected as a whole and the host
// starts afresh: its requests reach the planner and the run completes.
TEST(LinkApp, ACoreImageWithFieldsOutOfRangeIsRejectedAndNothingWedges) {
  const route::RouteMap map = etl_map();
  const route::State from{3, 3, route::Dir::S}, to{15, 9, route::Dir::E};
  const auto dir = std::filesystem::temp_directory_path();
  const std::string journal = (dir / "rig_app_badcore.journal").string();
  const std::string core_path = (dir / "rig_app_badcore.core").string();
  std::filesystem::remove(journal);
  std::filesystem::remove(core_path);
  {
    control::CoreMemory core;
    ASSERT_FALSE(core.open(core_path, nullptr));
    control::CoreImage image;
    image.have_started = 1;
    image.running = 1;
    image.last_started_id = 3;
    image.dp_x = -5;  // off the map and off the wire
    image.dp_y = 9;
    image.running_from_x = 3;
    image.running_from_y = 9;
    ASSERT_TRUE(core.write(image));  // a valid checksum
  }
  link::InprocBus bus(3, {});
  link::FrameTransport& plan_port = bus.add_port();
  link::FrameTransport& ctrl_port = bus.add_port();
  planning::SimExecutor world(map, {{7, 9}}, from);
  PlanningHost host(map, plan_port, 100, journal, from, to);
  ControlHost ctrl(map, ctrl_port, 7, core_path, world);
  EXPECT_FALSE(ctrl.was_running) << "nothing of the image is used";
  for (std::uint64_t now = 1000; now < 600'000'000 && !host.server.finished(); now += 1000) {
    bus.advance_to(now);
    link::CanFrame f;
    while (plan_port.receive(f)) host.endpoint->on_frame(f, now);
    while (ctrl_port.receive(f)) ctrl.endpoint->on_frame(f, now);
    host.server.pump(now);
    ctrl.source.pump(now);
    host.endpoint->poll(now);
    ctrl.endpoint->poll(now);
    if (now % 20'000 == 0) ctrl.exec.step();
  }
  EXPECT_EQ(host.planner.status(), planning::PlannerStatus::AtGoal);
  EXPECT_EQ(world.robot(), to);
  EXPECT_EQ(ctrl.source.stats().unsendable, 0u);
  std::filesystem::remove(journal);
  std::filesystem::remove(core_path);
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
      {.kind = K::Report, .n = 5,
       .report = {.ok = false, .reason = route::FailReason::Interrupted, .last_decision_point = {3, 9},
                  .heading = route::Dir::W, .distance_since_dp_m = -1.5, .position_trusted = false}},
      {.kind = K::Cancelled, .n = 4},
  };
  for (const auto& e : events) {
    std::string why;
    const auto back = planning::parse_journal_line(planning::to_line(e), &why);
    ASSERT_TRUE(back) << planning::to_line(e) << ": " << why;
    EXPECT_EQ(planning::to_line(*back), planning::to_line(e));
    EXPECT_EQ(back->report.position_trusted, e.report.position_trusted);
    EXPECT_EQ(back->report.distance_since_dp_m, e.report.distance_since_dp_m);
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
