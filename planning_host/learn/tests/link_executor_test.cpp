// The learner's primitives over the link (link_executor.hpp, PROTOCOL.md §13) on the
// in-process bus, executed as on the rig: the control host's ExperimentServer in front of
// firmware_sim's ManipulatorWorld (the arm). With seeded loss and duplication, with the
// control host restarted at a primitive number (its session, its server and — from its
// journal — its memory; also in the window after the arm acted and before the journal was
// written), and with the planner killed and started again from its journal, every
// primitive is performed by the arm exactly once (oracle: the arm's application log), and
// the learned domain is the one the in-process run learns.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <variant>

#include "control_host/experiment_server.hpp"
#include "firmware_sim/manipulator_world.hpp"
#include "link/inproc_bus.hpp"
#include "link/learn_wire.hpp"
#include "link/session.hpp"
#include "planning_host/learn/link_executor.hpp"
#include "strips/pddl.hpp"
#include "planning_host/learn/pddl_worlds.hpp"
#include "planning_host/learn/strips_learner.hpp"

namespace rig::learn {
namespace {

const std::string kDomains = RIG_LEARN_DOMAINS_DIR;

pddl::Domain domain_file(const std::string& name) {
  auto d = pddl::load_domain(kDomains + "/" + name + ".pddl");
  return std::get<pddl::Domain>(d);
}

std::string temp_path(const std::string& name) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("link_executor_test_" + std::to_string(::getpid()) + "_" + name)).string();
  std::remove(path.c_str());
  return path;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void spit(const std::string& path, const std::string& bytes) { std::ofstream(path, std::ios::binary) << bytes; }

// The rig on the in-process bus: the planner's executor, the control host (its endpoint and
// ExperimentServer with a journal) and the arm (ManipulatorWorld, which outlives restarts).
struct Rig {
  Rig(const strips::Task& task, sim::ManipulatorWorld& arm_world, std::uint64_t seed, const link::BusFaults& faults,
      const std::string& name)
      : arm(arm_world), bus(seed, faults), control_journal(temp_path(name + ".control")),
        planner_journal(temp_path(name + ".planner")) {
    planner_port = &bus.add_port();
    host_port = &bus.add_port();
    start_planner(task, 1);
    start_control_host(1);
  }
  ~Rig() {
    std::remove(control_journal.c_str());
    std::remove(planner_journal.c_str());
  }
  static link::LinkConfig config(link::Role role, std::uint16_t epoch) {
    link::LinkConfig c;
    c.role = role;
    c.local_epoch = epoch;
    return c;
  }
  void start_planner(const strips::Task& task, std::uint16_t epoch) {
    planner.reset();
    executor = std::make_unique<LinkActionExecutor>(task, [this] { return step(); });
    planner = std::make_unique<link::LinkEndpoint>(*planner_port, *executor, config(link::Role::Planner, epoch));
    executor->attach(*planner, [this] { return now_us; });
    ASSERT_EQ(executor->open_journal(planner_journal), std::nullopt);
  }
  void start_control_host(std::uint16_t epoch) {
    host.reset();
    server = std::make_unique<control::ExperimentServer>(arm);
    ASSERT_EQ(server->open_journal(control_journal), std::nullopt);
    host = std::make_unique<link::LinkEndpoint>(*host_port, *server, config(link::Role::ControlHost, epoch));
    server->attach(*host, [this] { return now_us; });
  }
  std::size_t performed() const { return arm.application_log().size(); }
  // One millisecond of the rig. The control host is killed and started again (a new
  // incarnation; the arm and its log stay) once the arm has performed primitive
  // `restart_at`; with `torn_journal` its journal is put back as it was before that
  // primitive, as if the kill came between the arm's act and the journal's write. The
  // planner is "killed" (step() returns false, the executor throws) once the arm has
  // performed `kill_planner_at`.
  bool step() {
    now_us += 1000;
    bus.advance_to(now_us);
    link::CanFrame f;
    while (planner_port->receive(f)) planner->on_frame(f, now_us);
    while (host_port->receive(f)) host->on_frame(f, now_us);
    planner->poll(now_us);
    host->poll(now_us);
    server->poll();
    const std::uint32_t last = performed() ? arm.application_log().back().primitive : 0;
    if (restart_at && last + 1 == restart_at) journal_before = slurp(control_journal);
    if (!restarted && restart_at && last == restart_at) {
      restarted = true;
      while (host_port->receive(f)) {}  // what the killed process had not read is gone
      if (torn_journal) spit(control_journal, journal_before);
      start_control_host(2);
    }
    if (!planner_killed && kill_planner_at && last == kill_planner_at) {
      planner_killed = true;
      return false;
    }
    return ++steps < 50'000'000;
  }

  sim::ManipulatorWorld& arm;
  link::InprocBus bus;
  std::string control_journal, planner_journal, journal_before;
  std::unique_ptr<control::ExperimentServer> server;
  std::unique_ptr<LinkActionExecutor> executor;
  link::FrameTransport* planner_port = nullptr;
  link::FrameTransport* host_port = nullptr;
  std::unique_ptr<link::LinkEndpoint> planner, host;
  std::uint64_t now_us = 0;
  long steps = 0;
  std::uint32_t restart_at = 0, kill_planner_at = 0;
  bool torn_journal = false, restarted = false, planner_killed = false;
};

StripsLearnResult learn_in_process(const pddl::Domain& truth, const pddl::Problem& p) {
  const strips::Task task(truth.without_preconditions(), p);
  strips::World world(task, truth, task.make_state(p.init));
  strips::SimulatedActionExecutor ex(world);
  StripsLearner learner(task, ex, nullptr);
  return learner.learn(task.ground_all(p.goal));
}

struct Case {
  std::string family;
  std::uint64_t seed;
  double drop, duplicate;
  std::uint32_t restart_at = 0;
  bool torn_journal = false;
  std::uint32_t kill_planner_at = 0;
};

class LearnOverLink : public ::testing::TestWithParam<Case> {};

TEST_P(LearnOverLink, EveryPrimitiveIsAppliedExactlyOnceAndTheLearnedDomainIsTheInProcessOne) {
  const Case c = GetParam();
  const pddl::Domain truth = domain_file(c.family);
  const pddl::Problem p = make_pddl_problem(c.family, 6, 1);
  const StripsLearnResult reference = learn_in_process(truth, p);

  const strips::Task task(truth.without_preconditions(), p);
  sim::ManipulatorWorld arm(truth, p);
  link::BusFaults faults;
  faults.drop = c.drop;
  faults.duplicate = c.duplicate;
  Rig rig(task, arm, c.seed, faults, c.family + std::to_string(c.seed));
  rig.restart_at = c.restart_at;
  rig.torn_journal = c.torn_journal;
  rig.kill_planner_at = c.kill_planner_at;
  StripsLearnResult r;
  try {
    StripsLearner learner(task, *rig.executor, nullptr);
    r = learner.learn(task.ground_all(p.goal));
    ASSERT_EQ(c.kill_planner_at, 0u) << "the planner was to be killed";
  } catch (const std::runtime_error&) {
    ASSERT_TRUE(rig.planner_killed);
    rig.start_planner(task, 2);  // a new incarnation, from the journal
    StripsLearner learner(task, *rig.executor, nullptr);
    r = learner.learn(task.ground_all(p.goal));
    EXPECT_GE(rig.executor->replayed(), static_cast<int>(c.kill_planner_at) - 1);
  }

  EXPECT_TRUE(r.goal_achieved);
  EXPECT_TRUE(same_preconditions(r.learned, reference.learned));
  EXPECT_EQ(r.stats.primitives, reference.stats.primitives);
  // Exactly once: the arm performed 1 (the first observation), 2, 3, ..., each once, in
  // order, one per primitive the learner tried.
  const auto& log = arm.application_log();
  ASSERT_EQ(static_cast<int>(log.size()), r.stats.primitives + 1);
  for (std::size_t i = 0; i < log.size(); ++i) EXPECT_EQ(log[i].primitive, i + 1) << "at " << i;
  EXPECT_EQ(log[0].action, -1);  // "observe"
  // The world agrees with the planner's last observation (nothing applied behind its back).
  EXPECT_EQ(arm.state(), rig.executor->observe());
  if (c.restart_at) {
    EXPECT_TRUE(rig.restarted);
    // The report of the primitive performed at the restart was lost with the old session:
    // the assignment came again and was answered from memory (the journal), or — the
    // journal torn — by the arm as a repeat; never performed again.
    if (c.torn_journal) {
      EXPECT_EQ(rig.server->recovered_from_arm(), 1);
      EXPECT_GE(arm.repeats(), 1);
    } else {
      EXPECT_TRUE(rig.server->resumed());
      EXPECT_GE(rig.server->repeats_answered(), 1);
    }
  }
  if (c.drop > 0) {
    EXPECT_GT(rig.bus.counters().dropped, 0u);
  }
  if (c.duplicate > 0) {
    EXPECT_GT(rig.bus.counters().duplicated, 0u);
  }
  std::cout << "[ " << c.family << " ] primitives " << r.stats.primitives << ", resent " << rig.executor->resends()
            << ", replayed " << rig.executor->replayed() << ", answered from memory "
            << rig.server->repeats_answered() << ", stale ignored " << rig.server->stale_ignored()
            << ", frames dropped " << rig.bus.counters().dropped << ", duplicated "
            << rig.bus.counters().duplicated << "\n";
}

INSTANTIATE_TEST_SUITE_P(Faults, LearnOverLink,
                         ::testing::Values(Case{"gripper", 1, 0.0, 0.0}, Case{"gripper", 7, 0.1, 0.1},
                                           Case{"keys", 11, 0.15, 0.05}, Case{"workshop", 3, 0.05, 0.2},
                                           Case{"gripper", 5, 0.05, 0.05, 9},
                                           Case{"keys", 13, 0.05, 0.05, 7, true},
                                           Case{"workshop", 17, 0.05, 0.1, 0, false, 6},
                                           Case{"gripper", 19, 0.1, 0.05, 5, true, 11}),
                         [](const auto& p) {
                           return p.param.family + "_seed" + std::to_string(p.param.seed) +
                                  (p.param.restart_at ? (p.param.torn_journal ? "_restartTorn" : "_restart") : "") +
                                  (p.param.kill_planner_at ? "_killPlanner" : "");
                         });

// A report lost for good: the server answers the repeated assignment from its memory and
// the arm is not moved twice.
TEST(ExperimentServer, ARepeatedAssignmentIsAnsweredFromTheLogNotApplied) {
  const pddl::Domain truth = domain_file("gripper");
  const pddl::Problem p = make_pddl_problem("gripper", 5, 1);
  sim::ManipulatorWorld arm(truth, p);
  const strips::Task& task = arm.task();
  link::InprocBus bus(1, {});
  control::ExperimentServer server(arm);
  struct Sink final : link::LinkListener {
    std::vector<link::LearnReport> reports;
    std::vector<std::vector<std::uint8_t>> raw;
    void on_message(const link::AppMessage&) override {}
    void on_large_message(link::LargeKind, std::span<const std::uint8_t> b) override {
      raw.emplace_back(b.begin(), b.end());
      link::LearnReport r;
      ASSERT_EQ(link::decode_learn_report(raw.back(), r), "");
      reports.push_back(r);
    }
    void on_link_event(const link::LinkEvent&) override {}
  } sink;
  auto& a = bus.add_port();
  auto& b = bus.add_port();
  link::LinkEndpoint planner(a, sink, Rig::config(link::Role::Planner, 1));
  link::LinkEndpoint host(b, server, Rig::config(link::Role::ControlHost, 1));
  std::uint64_t now = 0;
  server.attach(host, [&] { return now; });
  auto run = [&](int ms) {
    for (int i = 0; i < ms; ++i) {
      now += 1000;
      link::CanFrame f;
      while (a.receive(f)) planner.on_frame(f, now);
      while (b.receive(f)) host.on_frame(f, now);
      planner.poll(now);
      host.poll(now);
      server.poll();
    }
  };
  const bool in_a = task.to_string(arm.state()).find("(at-robby rooma)") != std::string::npos;
  const int move = task.find_action("move", {in_a ? "rooma" : "roomb", in_a ? "roomb" : "rooma"});
  ASSERT_GE(move, 0);
  const std::string text = task.action_name(move);
  link::LearnBuffer buf;
  const std::size_t n = link::encode_learn_assign({1, 1, text}, buf);
  for (int copy = 0; copy < 3; ++copy) {
    while (planner.send_large(link::LargeKind::LearnAssign, std::span(buf.data(), n), now) !=
           link::SendStatus::Accepted)
      run(1);
    run(200);
  }
  ASSERT_EQ(arm.application_log().size(), 1u);
  EXPECT_EQ(arm.application_log()[0].action, move);
  EXPECT_EQ(server.performed(), 1);
  EXPECT_EQ(server.repeats_answered(), 2);
  EXPECT_EQ(arm.repeats(), 0);  // the server answered; the arm was only read
  ASSERT_EQ(sink.reports.size(), 3u);
  EXPECT_TRUE(sink.reports[0].applied);
  EXPECT_FALSE(sink.reports[0].from_log);
  EXPECT_TRUE(sink.reports[1].from_log && sink.reports[2].from_log);
  EXPECT_TRUE(sink.reports[1].applied);
}

// A journal that is not this run's, or not a journal: the error names file and line, or
// the primitive where the run and the journal part.
TEST(LinkActionExecutorJournal, ABadOrForeignJournalIsNamed) {
  const pddl::Domain truth = domain_file("gripper");
  const pddl::Problem p = make_pddl_problem("gripper", 5, 1);
  const strips::Task task(truth.without_preconditions(), p);
  const std::string path = temp_path("bad.journal");
  spit(path, "1 applied observe\t(free left)\n2 maybe (move rooma roomb)\t\n");
  LinkActionExecutor ex(task, [] { return false; });
  EXPECT_EQ(ex.open_journal(path), path + ":2: 'maybe' is neither applied nor refused");
  spit(path, "1 applied observe\t(free middle)\n");
  LinkActionExecutor ex2(task, [] { return false; });
  const auto unknown = ex2.open_journal(path);
  ASSERT_TRUE(unknown.has_value());
  EXPECT_NE(unknown->find(path + ":1: "), std::string::npos) << *unknown;
  EXPECT_NE(unknown->find("(free middle)"), std::string::npos) << *unknown;
  // Another run's journal: its primitive 1 is no observation.
  spit(path, "1 applied (move rooma roomb)\t(free left)\n");
  LinkActionExecutor ex3(task, [] { return false; });
  ASSERT_EQ(ex3.open_journal(path), std::nullopt);
  try {
    ex3.observe();
    ADD_FAILURE() << "a foreign journal was replayed";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("the journal's primitive 1 is (move rooma roomb), this run asks for observe"),
              std::string::npos)
        << e.what();
  }
  std::remove(path.c_str());
}

TEST(LearnWire, RoundTripsAndNamesTheBadField) {
  link::LearnBuffer buf;
  const std::size_t n = link::encode_learn_assign({42, 7, "(pick ball0 rooma left)"}, buf);
  link::LearnAssign a;
  ASSERT_EQ(link::decode_learn_assign(std::span(buf.data(), n), a), "");
  EXPECT_EQ(a.primitive, 42u);
  EXPECT_EQ(a.experiment, 7);
  EXPECT_EQ(a.action, "(pick ball0 rooma left)");
  EXPECT_EQ(link::decode_learn_assign(std::span(buf.data(), n - 1), a),
            "LearnAssign action length does not match the message");
  const std::size_t m = link::encode_learn_report({9, true, true, "(free left)"}, buf);
  link::LearnReport r;
  ASSERT_EQ(link::decode_learn_report(std::span(buf.data(), m), r), "");
  EXPECT_TRUE(r.applied && r.from_log);
  EXPECT_EQ(r.facts, "(free left)");
  buf[4] = 4;
  EXPECT_EQ(link::decode_learn_report(std::span(buf.data(), m), r), "LearnReport flags has bits beyond applied and from-log");
  EXPECT_EQ(link::encode_learn_assign({1, 0, std::string(300, 'x')}, buf), 0u);
}

}  // namespace
}  // namespace rig::learn
