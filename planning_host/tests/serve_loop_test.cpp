// serve_loop: the serve commands' one loop against a scripted run — it ends when the run
// has finished only after the control hosts have asked again (or the wait is over), saves
// the history map when it grows, times out, holds for the operator and stops on a signal.
#include <gtest/gtest.h>

#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <limits>
#include <string>

#include "link/endpoint_loop.hpp"
#include "planning_host/serve_loop.hpp"
#include "util/stop_signal.hpp"

namespace rig::planning {
namespace {

// A run that finishes after `finish_after` pumps; its control hosts ask again after
// `ask_after` more deliveries.
class ScriptedRun final : public ServedRun {
 public:
  int finish_after = std::numeric_limits<int>::max();  // never, unless set
  int ask_after = 0;
  int hold_rounds = 0;  // rounds that hold for the operator
  int pumps = 0, delivers = 0, delivered_for = 0, console_updates = 0, truths = 0;
  std::uint64_t last_deliver_for_us = 0;
  HistoryMap map;
  int finding_at_pump = -1;  // the pump that records a finding

  void deliver(std::uint64_t) override {
    ++delivers;
    if (finished()) ++delivers_after_finish;
  }
  void deliver_for(std::uint64_t us) override {
    ++delivered_for;
    last_deliver_for_us = us;
  }
  OperatorAnswer operate(const OperatorCommand&) override { return {}; }
  void pump(std::uint64_t) override {
    ++pumps;
    if (pumps == finding_at_pump) map.record({.cell = {7, 9}, .from = {3, 9, route::Dir::E}, .when = "2026-12-25T11:00:00Z", .source = "exec"});
  }
  void update_console(std::uint64_t) override { ++console_updates; }
  void take_truth() override { ++truths; }
  const HistoryMap& history() const override { return map; }
  std::string status_line() const override { return "scripted"; }
  bool finished() const override { return pumps >= finish_after; }
  bool asked_since_last_report() const override { return delivers_after_finish > ask_after; }
  bool holds_for_operator() override { return hold_rounds-- > 0; }

  int delivers_after_finish = 0;
};

ServeLoopConfig quiet_config(double timeout_s = 600) {
  ServeLoopConfig c;
  c.command = "serve_loop_test";
  c.tag = "[test]";
  c.timeout_s = timeout_s;
  return c;
}

TEST(ServeLoop, EndsAFinishedRunOnceTheControlHostsAskedAgainThenLetsTheLastAcksGo) {
  ScriptedRun run;
  run.finish_after = 3;
  run.ask_after = 4;
  EXPECT_EQ(serve_loop(run, quiet_config(), link::monotonic_now_us()), ServeEnd::Finished);
  EXPECT_EQ(run.pumps, 3);
  EXPECT_EQ(run.delivers_after_finish, 5) << "the end-of-run wait delivers until the hosts have asked";
  EXPECT_EQ(run.delivered_for, 1);
  EXPECT_EQ(run.last_deliver_for_us, 300'000u);
  EXPECT_EQ(run.console_updates, 0) << "no console, no view";
}

TEST(ServeLoop, WithAConsoleEveryRoundTakesTheTruthAndUpdatesTheViewAndOnceMoreAtTheEnd) {
  ScriptedRun run;
  run.finish_after = 4;
  ConsoleHub hub;
  ServeLoopConfig c = quiet_config();
  c.console = &hub;
  EXPECT_EQ(serve_loop(run, c, link::monotonic_now_us()), ServeEnd::Finished);
  EXPECT_EQ(run.truths, 4);
  EXPECT_EQ(run.console_updates, 5);
}

TEST(ServeLoop, TimesOutAndHoldingForTheOperatorIsNoTimeout) {
  ScriptedRun run;
  EXPECT_EQ(serve_loop(run, quiet_config(0.05), link::monotonic_now_us()), ServeEnd::TimedOut);
  ScriptedRun held;
  held.hold_rounds = 10;
  held.finish_after = 5;  // finished while held: the hold wins until it is over
  const std::uint64_t long_ago = link::monotonic_now_us() - 10'000'000;
  EXPECT_EQ(serve_loop(held, quiet_config(0.05), long_ago), ServeEnd::Finished);
  EXPECT_EQ(held.pumps, 11);
}

TEST(ServeLoop, SavesTheHistoryMapWhenItGrows) {
  const std::string path = "/tmp/serve_loop_test." + std::to_string(::getpid()) + ".map";
  std::filesystem::remove(path);
  ScriptedRun run;
  run.finish_after = 3;
  run.finding_at_pump = 2;
  ServeLoopConfig c = quiet_config();
  c.history_path = path;
  EXPECT_EQ(serve_loop(run, c, link::monotonic_now_us()), ServeEnd::Finished);
  auto loaded = HistoryMap::load(path);
  ASSERT_TRUE(std::holds_alternative<HistoryMap>(loaded));
  EXPECT_EQ(std::get<HistoryMap>(loaded).entries().size(), 1u);
  HistoryMap start;
  EXPECT_EQ(load_start_history(path, start), std::nullopt);
  EXPECT_EQ(start.entries().size(), 1u);
  std::filesystem::remove(path);
  EXPECT_EQ(load_start_history(path, start), std::nullopt) << "a missing file is an empty history";
  EXPECT_TRUE(start.entries().empty());
}

TEST(ServeLoop, StopsOnASignal) {
  util::catch_stop_signals();
  ASSERT_EQ(std::raise(SIGTERM), 0);
  ScriptedRun run;
  EXPECT_EQ(serve_loop(run, quiet_config(), link::monotonic_now_us()), ServeEnd::Stopped);
  EXPECT_EQ(run.pumps, 0);
  util::detail::g_stop_requested = 0;
}

}  // namespace
}  // namespace rig::planning
