// The learner's primitives over the link (link_executor.hpp, PROTOCOL.md §13) on the
// in-process bus: with seeded loss and duplication, and with the executing end's session
// restarted at a primitive number, every primitive is applied to the true world exactly
// once (oracle: the server's application log, beside the world's own count), and the
// learned domain is the one the in-process run learns.
#include <gtest/gtest.h>

#include <memory>
#include <variant>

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

struct Rig {
  Rig(const strips::Task& task, strips::World& world, std::uint64_t seed, const link::BusFaults& faults)
      : bus(seed, faults), server(task, world),
        executor(task, [this] { return step(); }) {
    planner_port = &bus.add_port();
    host_port = &bus.add_port();
    planner = std::make_unique<link::LinkEndpoint>(*planner_port, executor, config(link::Role::Planner, 1));
    host = std::make_unique<link::LinkEndpoint>(*host_port, server, config(link::Role::ControlHost, 1));
    executor.attach(*planner, [this] { return now_us; });
    server.attach(*host, [this] { return now_us; });
  }
  static link::LinkConfig config(link::Role role, std::uint16_t epoch) {
    link::LinkConfig c;
    c.role = role;
    c.local_epoch = epoch;
    return c;
  }
  // One millisecond of the rig; a restart of the executing end's link (a new incarnation
  // of the control host; the world and its log are the robot's) when primitive
  // `restart_at` has just been applied.
  bool step() {
    now_us += 1000;
    bus.advance_to(now_us);
    link::CanFrame f;
    while (planner_port->receive(f)) planner->on_frame(f, now_us);
    while (host_port->receive(f)) host->on_frame(f, now_us);
    planner->poll(now_us);
    host->poll(now_us);
    server.poll();
    if (!restarted && restart_at && !server.application_log().empty() &&
        server.application_log().back().primitive == restart_at) {
      restarted = true;
      while (host_port->receive(f)) {}  // what the killed process had not read is gone
      host = std::make_unique<link::LinkEndpoint>(*host_port, server, config(link::Role::ControlHost, 2));
      server.attach(*host, [this] { return now_us; });
    }
    return ++steps < 50'000'000;
  }

  link::InprocBus bus;
  ExperimentServer server;
  LinkActionExecutor executor;
  link::FrameTransport* planner_port = nullptr;
  link::FrameTransport* host_port = nullptr;
  std::unique_ptr<link::LinkEndpoint> planner, host;
  std::uint64_t now_us = 0;
  long steps = 0;
  std::uint32_t restart_at = 0;
  bool restarted = false;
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
  std::uint32_t restart_at;
};

class LearnOverLink : public ::testing::TestWithParam<Case> {};

TEST_P(LearnOverLink, EveryPrimitiveIsAppliedExactlyOnceAndTheLearnedDomainIsTheInProcessOne) {
  const Case c = GetParam();
  const pddl::Domain truth = domain_file(c.family);
  const pddl::Problem p = make_pddl_problem(c.family, 6, 1);
  const StripsLearnResult reference = learn_in_process(truth, p);

  const strips::Task task(truth.without_preconditions(), p);
  strips::World world(task, truth, task.make_state(p.init));
  link::BusFaults faults;
  faults.drop = c.drop;
  faults.duplicate = c.duplicate;
  Rig rig(task, world, c.seed, faults);
  rig.restart_at = c.restart_at;
  StripsLearner learner(task, rig.executor, nullptr);
  const StripsLearnResult r = learner.learn(task.ground_all(p.goal));

  EXPECT_TRUE(r.goal_achieved);
  EXPECT_TRUE(same_preconditions(r.learned, reference.learned));
  EXPECT_EQ(r.stats.primitives, reference.stats.primitives);
  // Exactly once: the log holds primitives 2, 3, ... (1 was the first observation), each
  // once, in order, one per primitive the learner tried.
  const auto& log = rig.server.application_log();
  ASSERT_EQ(static_cast<int>(log.size()), r.stats.primitives);
  for (std::size_t i = 0; i < log.size(); ++i) EXPECT_EQ(log[i].primitive, i + 2) << "at " << i;
  // The world agrees with the planner's last observation (nothing applied behind its back).
  EXPECT_EQ(world.state(), rig.executor.observe());
  if (c.restart_at) {
    EXPECT_TRUE(rig.restarted);
    // The report of the primitive applied at the restart was lost with the old session:
    // the assignment came again and was answered from the log, not applied again.
    EXPECT_GE(rig.server.repeats_answered(), 1);
  }
  if (c.drop > 0) {
    EXPECT_GT(rig.bus.counters().dropped, 0u);
  }
  if (c.duplicate > 0) {
    EXPECT_GT(rig.bus.counters().duplicated, 0u);
  }
  std::cout << "[ " << c.family << " ] primitives " << r.stats.primitives << ", resent " << rig.executor.resends()
            << ", answered from the log " << rig.server.repeats_answered() << ", stale ignored "
            << rig.server.stale_ignored() << ", frames dropped " << rig.bus.counters().dropped << ", duplicated "
            << rig.bus.counters().duplicated << "\n";
}

INSTANTIATE_TEST_SUITE_P(Faults, LearnOverLink,
                         ::testing::Values(Case{"gripper", 1, 0.0, 0.0, 0}, Case{"gripper", 7, 0.1, 0.1, 0},
                                           Case{"keys", 11, 0.15, 0.05, 0}, Case{"workshop", 3, 0.05, 0.2, 0},
                                           Case{"gripper", 5, 0.05, 0.05, 9}),
                         [](const auto& p) {
                           return p.param.family + "_seed" + std::to_string(p.param.seed) +
                                  (p.param.restart_at ? "_restart" : "");
                         });

// A report lost for good: the server answers the repeated assignment from its log and the
// world is not touched twice.
TEST(ExperimentServer, ARepeatedAssignmentIsAnsweredFromTheLogNotApplied) {
  const pddl::Domain truth = domain_file("gripper");
  const pddl::Problem p = make_pddl_problem("gripper", 5, 1);
  const strips::Task task(truth.without_preconditions(), p);
  strips::World world(task, truth, task.make_state(p.init));
  link::InprocBus bus(1, {});
  ExperimentServer server(task, world);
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
  int move = -1;
  for (int g = 0; g < static_cast<int>(task.actions().size()); ++g)
    if (world.applicable(g) && task.actions()[static_cast<std::size_t>(g)].schema == 0) move = g;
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
  ASSERT_EQ(server.application_log().size(), 1u);
  EXPECT_EQ(server.repeats_answered(), 2);
  ASSERT_EQ(sink.reports.size(), 3u);
  EXPECT_TRUE(sink.reports[0].applied);
  EXPECT_FALSE(sink.reports[0].from_log);
  EXPECT_TRUE(sink.reports[1].from_log && sink.reports[2].from_log);
  EXPECT_TRUE(sink.reports[1].applied);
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
