// run.mcap of a real §3.1 run (tests/run-section31/: tools/demo's candump.log, trace.json
// and truth.log of the default scenario, (7,9) blocked, classic CAN), read back by
// read_mcap and held to the run's files: one message per truth entry and per CAN frame,
// a camera frame every 4th tick, the planner's belief ending on the goal, every channel's
// times within the bus's span and each channel's in order.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "record/mcap_reader.hpp"
#include "record/run_recording.hpp"

namespace rig::record {
namespace {

const std::string kRun = RIG_RECORD_FIXTURE;

RecordingInputs fixture_inputs() {
  RecordingInputs in;
  in.map = std::get<route::RouteMap>(route::RouteMap::load(RIG_MAPS_DIR "/etl1975.map"));
  in.true_blocks = {{7, 9}};
  std::string error;
  in.can = *read_can_lines(kRun + "/candump.log", &error);
  std::string truth_error;
  in.robots.push_back({"rig", 1, *sim::read_truth_log(kRun + "/truth.log", &truth_error)});
  in.trace = read_trace(kRun + "/trace.json", in.can, &error);
  EXPECT_TRUE(in.trace) << error;
  return in;
}

struct Read {
  McapContents contents;
  std::map<std::string, std::vector<const McapMessage*>> by_topic;
};

Read record(const RecordingInputs& in) {
  std::ostringstream out;
  McapWriter w(out, {"", "test", 64 * 1024});
  write_recording(in, w);
  const std::string file = out.str();
  std::string error;
  auto m = read_mcap({reinterpret_cast<const std::uint8_t*>(file.data()), file.size()}, &error);
  EXPECT_TRUE(m) << error;
  Read r{*std::move(m), {}};
  std::map<std::uint16_t, std::string> topic;
  for (const auto& c : r.contents.channels) topic[c.id] = c.topic;
  for (const auto& msg : r.contents.messages) r.by_topic[topic[msg.channel_id]].push_back(&msg);
  return r;
}

nlohmann::json json_of(const McapMessage& m) { return nlohmann::json::parse(m.data.begin(), m.data.end()); }

TEST(RunRecording, OneMessagePerTruthEntryAndCanFrame) {
  const RecordingInputs in = fixture_inputs();
  const Read r = record(in);
  EXPECT_EQ(r.by_topic.size(), 10u);
  EXPECT_EQ(r.by_topic.at("/truth/pose").size(), in.robots[0].entries.size());
  EXPECT_EQ(r.by_topic.at("/tf").size(), in.robots[0].entries.size());
  EXPECT_EQ(r.by_topic.at("/can/frames").size(), in.can.size());
  EXPECT_EQ(r.by_topic.at("/map").size(), 1u);
  std::size_t ticks = 0;
  for (const auto& e : in.robots[0].entries) ticks += e.kind == sim::TruthEntry::Kind::Tick;
  EXPECT_EQ(r.by_topic.at("/camera/image").size(), (ticks + 3) / 4);  // every 4th tick, the first included
  EXPECT_EQ(r.by_topic.at("/log").size(), in.trace->size());          // one line per trace event
  EXPECT_GT(r.contents.chunk_count, 10u);
}

TEST(RunRecording, BeliefEndsOnTheGoalAndTruthNearIt) {
  const Read r = record(fixture_inputs());
  const auto belief = json_of(*r.by_topic.at("/belief/pose").back());
  // S(15,9,E): cell centre (0.5 * 15, -0.5 * 9) = (7.5, -4.5) m, heading 0 (w = 1).
  EXPECT_DOUBLE_EQ(belief["pose"]["position"]["x"].get<double>(), 7.5);
  EXPECT_DOUBLE_EQ(belief["pose"]["position"]["y"].get<double>(), -4.5);
  EXPECT_DOUBLE_EQ(belief["pose"]["orientation"]["w"].get<double>(), 1.0);
  const auto truth = json_of(*r.by_topic.at("/truth/pose").back());
  EXPECT_NEAR(truth["pose"]["position"]["x"].get<double>(), 7.5, 0.1);
  EXPECT_NEAR(truth["pose"]["position"]["y"].get<double>(), -4.5, 0.1);
}

TEST(RunRecording, EveryChannelInOrderWithinTheBusSpan) {
  const RecordingInputs in = fixture_inputs();
  const Read r = record(in);
  std::uint64_t first = in.can.front().t_ns, last = 0;
  for (const auto& c : in.can) last = std::max(last, c.t_ns);
  for (const auto& [topic, messages] : r.by_topic) {
    if (topic == "/can/frames") continue;  // candump.log's own order (RecordingCanIsTheLog)
    for (std::size_t i = 0; i < messages.size(); ++i) {
      EXPECT_GE(messages[i]->log_time_ns, first) << topic;
      EXPECT_LE(messages[i]->log_time_ns, last) << topic;
      if (i > 0) {
        EXPECT_GE(messages[i]->log_time_ns, messages[i - 1]->log_time_ns) << topic;
      }
    }
  }
}

TEST(RunRecording, CanIsTheLogLineForLine) {
  const RecordingInputs in = fixture_inputs();
  const Read r = record(in);
  const auto& can = r.by_topic.at("/can/frames");
  ASSERT_EQ(can.size(), in.can.size());
  for (std::size_t i = 0; i < can.size(); ++i) {
    const auto j = json_of(*can[i]);
    EXPECT_EQ(can[i]->log_time_ns, in.can[i].t_ns);
    EXPECT_EQ(can[i]->sequence, i);
    EXPECT_EQ(j["id"].get<std::uint32_t>(), in.can[i].frame.id);
    ASSERT_EQ(j["data"].size(), in.can[i].frame.len);
    for (std::size_t b = 0; b < in.can[i].frame.len; ++b) EXPECT_EQ(j["data"][b].get<int>(), in.can[i].frame.data[b]);
  }
}

// The truth reaches the bus through the ends of actions: the end of action 1 (sim 13.15 s
// in this run's truth log) is the first ExecReport of action 1 on the bus.
TEST(RunRecording, TruthIsAnchoredOnTheExecReports) {
  const RecordingInputs in = fixture_inputs();
  const SimClock clock = align_truth(in.robots[0], in.can);
  EXPECT_GE(clock.anchors(), 10u);  // 14 actions ran; resent reports may be left out
  for (const auto& e : in.robots[0].entries)
    if (e.kind == sim::TruthEntry::Kind::ActionEnded && e.action_id == 1) {
      std::uint64_t report_ns = 0;
      for (const auto& c : in.can)
        if (!report_ns && c.frame.id == 0x151) report_ns = c.t_ns;  // ExecReport, up, node 1
      EXPECT_EQ(clock.to_bus_ns(e.t_s), report_ns);
    }
}

TEST(RunRecording, BadTraceNamesTheFile) {
  const std::string path = ::testing::TempDir() + "/bad-trace.json";
  std::ofstream(path) << "{\"not\": \"an array\"}";
  std::string error;
  EXPECT_FALSE(read_trace(path, {}, &error));
  EXPECT_NE(error.find(path), std::string::npos) << error;
}

}  // namespace
}  // namespace rig::record
