// tools/candecode on a crafted candump log (label unit: no CAN needed): one line per frame,
// decoded; repeats marked; malformed frames shown as MALFORMED; an unreadable line reported
// with source:line:col and exit status 1; --help and bad usage.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "link/auth.hpp"
#include "link/candump_log.hpp"
#include "link/inproc_bus.hpp"
#include "link/messages.hpp"
#include "link/session.hpp"

namespace rig::link {
namespace {

struct ToolRun {
  int status = -1;
  std::string out, err;
};

ToolRun run_tool(const std::string& args, const std::string& stdin_path = "") {
  const std::string err_path = "/tmp/rig-candecode-err-" + std::to_string(::getpid());
  std::string cmd = std::string(RIG_CANDECODE) + " " + args + " 2>" + err_path;
  if (!stdin_path.empty()) cmd += " <" + stdin_path;
  ToolRun r;
  std::FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) r.out += buf;
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  std::ifstream e(err_path);
  std::stringstream ss;
  ss << e.rdbuf();
  r.err = ss.str();
  std::remove(err_path.c_str());
  return r;
}

std::vector<std::string> lines_of(const std::string& s) {
  std::vector<std::string> v;
  std::istringstream in(s);
  std::string l;
  while (std::getline(in, l)) v.push_back(l);
  return v;
}

class CandecodeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = "/tmp/rig-candecode-" + std::to_string(::getpid()) + ".log";
    std::FILE* f = std::fopen(path_.c_str(), "w");
    ASSERT_NE(f, nullptr);
    CandumpRecorder rec(f, "vcan0", /*write_direction=*/false);
    std::uint64_t ts = 1'700'000'000'000'000;
    auto put = [&](CanFrame c) {
      c.timestamp_us = ts += 1000;
      rec.record(c, FrameDirection::Received);
    };
    CanFrame hb, assign, bad;
    ASSERT_EQ(encode_heartbeat(HeartbeatMsg{.epoch = 7, .peer_epoch = 12, .status = NodeStatus::Ready},
                               Direction::Up, 3, hb),
              EncodeError::None);
    ASSERT_EQ(encode_app(ActionAssignMsg{.action_id = 17, .action = route::Action::GoAhead,
                                         .state = {3, 3, route::Dir::S}},
                         Direction::Down, 3, SeqHeader{1, 5}, assign),
              EncodeError::None);
    bad = assign;
    bad.data[7] ^= 0xFF;
    put(hb);
    put(assign);
    put(assign);  // a retransmission
    put(bad);
    rec.flush();
    std::fputs("(1700000000.999999) vcan0 12#00\n", f);  // 2-digit id: unreadable
    CanFrame foreign;
    foreign.id = 0x5A5;
    foreign.len = 1;
    put(foreign);
    rec.flush();
    std::fclose(f);
  }
  void TearDown() override { std::remove(path_.c_str()); }
  std::string path_;
};

TEST_F(CandecodeTest, OneLinePerFrameWithRepeatsAndMalformedShown) {
  const ToolRun r = run_tool(path_);
  EXPECT_EQ(r.status, 1) << "an unreadable line makes the exit status 1";
  const auto out = lines_of(r.out);
  ASSERT_EQ(out.size(), 5u) << r.out;
  EXPECT_EQ(out[0], "(1700000000.001000) vcan0 213 up   n3 heartbeat epoch=7 peer=12 status=ready");
  EXPECT_EQ(out[1].rfind("(1700000000.002000) vcan0 103 down n3 action-assign tag=1 seq=5 aid=17", 0), 0u)
      << out[1];
  EXPECT_EQ(out[1].find("(repeat)"), std::string::npos);
  EXPECT_NE(out[2].find("(repeat)"), std::string::npos) << out[2];
  EXPECT_NE(out[3].find("MALFORMED bad-crc"), std::string::npos) << out[3];
  EXPECT_NE(out[4].find("5A5 MALFORMED not-rig-frame"), std::string::npos) << out[4];
  EXPECT_NE(r.err.find(path_ + ":5:27: CAN id must be 3 hex digits"), std::string::npos) << r.err;
}

TEST_F(CandecodeTest, ReadsStdinLikeAFile) {
  const ToolRun a = run_tool(path_);
  const ToolRun b = run_tool("-", path_);
  EXPECT_EQ(a.out, b.out);
  EXPECT_NE(b.err.find("<stdin>:5:27"), std::string::npos) << b.err;
}

// --json: one object per frame, the same frames as the text (the line is describe_frame's),
// with the decoded fields under the Wireshark dissector's names (tools/wireshark/rig.lua).
TEST_F(CandecodeTest, JsonGivesEveryFrameItsFields) {
  const ToolRun r = run_tool("--json " + path_);
  EXPECT_EQ(r.status, 1) << "an unreadable line makes the exit status 1 in JSON too";
  const auto out = lines_of(r.out);
  ASSERT_EQ(out.size(), 5u) << r.out;
  EXPECT_EQ(out[0],
            R"({"time":"1700000000.001000","iface":"vcan0","id":"213","data":"07000c0001d7",)"
            R"("line":"213 up   n3 heartbeat epoch=7 peer=12 status=ready","sent":false,"repeat":false,)"
            R"("fields":{"code":16,"prio":2,"type":"heartbeat","dir":"up","node":3,"crc":215,"crc_calc":215,)"
            R"("hb.epoch":7,"hb.peer":12,"hb.status":"ready"}})");
  EXPECT_NE(out[1].find(R"("tag":1,"seq":5,"aid":17,"action":"go-ahead","heading":"S","x":3,"y":3})"),
            std::string::npos) << out[1];
  EXPECT_NE(out[2].find(R"("repeat":true)"), std::string::npos) << out[2];
  EXPECT_NE(out[3].find(R"("error":"bad-crc")"), std::string::npos) << out[3];
  EXPECT_NE(out[4].find(R"("fields":{}})"), std::string::npos) << "not a rig frame: no fields " << out[4];
}

// The whole log of an authenticated session (in-process bus, 100 messages each way: the
// 6-bit numbers wrap) decoded with the key: every Auth frame checks out; with another key
// none does; without one they are marked unchecked.
TEST(Candecode, ChecksAuthFramesWithTheKey) {
  const std::string log_path = "/tmp/rig-candecode-auth-" + std::to_string(::getpid()) + ".log";
  const std::string key_path = log_path + ".key", other_path = log_path + ".other";
  for (const auto& [path, fill] : {std::pair{key_path, 'A'}, std::pair{other_path, 'B'}}) {
    std::ofstream(path) << std::string(16, fill);
    ::chmod(path.c_str(), 0600);
  }
  {
    AuthKey key;
    ASSERT_EQ(load_auth_key(key_path, key), std::nullopt);
    InprocBus bus(1, BusFaults{});
    FrameTransport& pp = bus.add_port();
    FrameTransport& hp = bus.add_port();
    FrameTransport& observer = bus.add_port();
    struct Sink final : LinkListener {
      int got = 0, large = 0;
      void on_message(const AppMessage&) override { ++got; }
      void on_large_message(LargeKind, std::span<const std::uint8_t>) override { ++large; }
      void on_link_event(const LinkEvent&) override {}
    } ps, hs;
    LinkConfig pc{.role = Role::Planner, .control_host_node = 3, .local_epoch = 40};
    pc.auth = key;
    LinkConfig hc = pc;
    hc.role = Role::ControlHost;
    hc.local_epoch = 50;
    LinkEndpoint planner(pp, ps, pc), host(hp, hs, hc);
    std::FILE* f = std::fopen(log_path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    CandumpRecorder rec(f, "vcan0", false);
    int sent = 0;
    bool map_sent = false;
    const std::vector<std::uint8_t> map(1000, 0x5A);  // 143 SegmentData frames, 6 blocks
    for (std::uint64_t now = 1000; now < 20'000'000 && (hs.got < 100 || ps.got < 100 || hs.large < 1);
         now += 1000) {
      if (!map_sent && planner.is_up())
        map_sent = planner.send_large(LargeKind::MapUpdate, map, now) == SendStatus::Accepted;
      if (sent < 100 && planner.is_up() &&
          planner.send(ActionAssignMsg{.action_id = static_cast<ActionId>(sent), .action = route::Action::GoAhead,
                                       .state = {1, 1, route::Dir::N}}, now) == SendStatus::Accepted) {
        host.send(ExecReportMsg{.action_id = static_cast<ActionId>(sent)}, now);
        ++sent;
      }
      bus.advance_to(now);
      CanFrame c;
      while (pp.receive(c)) planner.on_frame(c, now);
      while (hp.receive(c)) host.on_frame(c, now);
      planner.poll(now);
      host.poll(now);
      while (observer.receive(c)) {
        c.timestamp_us = now;
        rec.record(c, FrameDirection::Received);
      }
    }
    rec.flush();
    std::fclose(f);
    ASSERT_EQ(hs.got, 100);
    ASSERT_EQ(hs.large, 1);
  }
  auto count = [](const std::string& out, const std::string& what) {
    int n = 0;
    for (const auto& l : lines_of(out)) n += l.find(" auth for=") != std::string::npos && l.find(what) != std::string::npos;
    return n;
  };
  const ToolRun plain = run_tool(log_path);
  const int auth_lines = count(plain.out, "");
  // 200 messages, 143 SegmentData frames, their BlockAcks, Acks and heartbeats.
  EXPECT_GT(auth_lines, 350);
  EXPECT_GT(count(plain.out, "for=segment-data"), 142);
  EXPECT_GT(count(plain.out, "for=block-ack"), 5);
  EXPECT_EQ(count(plain.out, "[mac unchecked]"), auth_lines);
  const ToolRun keyed = run_tool("--auth-key-file " + key_path + " " + log_path);
  EXPECT_EQ(keyed.status, 0) << keyed.err;
  EXPECT_EQ(count(keyed.out, "[mac ok]"), auth_lines) << keyed.out;
  const ToolRun other = run_tool("--auth-key-file " + other_path + " " + log_path);
  EXPECT_EQ(count(other.out, "[mac BAD]"), auth_lines);
  ::chmod(key_path.c_str(), 0644);
  const ToolRun open_key = run_tool("--auth-key-file " + key_path + " " + log_path);
  EXPECT_EQ(open_key.status, 2);
  EXPECT_NE(open_key.err.find(key_path + ": the key file is accessible by group or others"), std::string::npos)
      << open_key.err;
  for (const std::string& p : {log_path, key_path, other_path}) std::remove(p.c_str());
}

// CAN FD (link/PROTOCOL.md §15): candump -L writes an FD frame as ID##F DATA; candecode reads
// it and decodes a 64-byte SegmentData frame and an 8-byte control frame carried as CAN FD,
// with the payload as sent.
TEST(Candecode, DecodesCanFdFrames) {
  const std::string path = "/tmp/rig-candecode-fd-" + std::to_string(::getpid()) + ".log";
  SegmentDataMsg m{.block_mod4 = 1, .request_ack = true, .index = 23, .len = 63, .bytes = {}};
  for (std::size_t i = 0; i < m.len; ++i) m.bytes[i] = static_cast<std::uint8_t>(i + 1);
  CanFrame data, ack;
  ASSERT_EQ(encode_segment_data(m, Direction::Down, 3, data), EncodeError::None);
  ASSERT_TRUE(data.fd);
  ASSERT_EQ(data.len, 64u);
  ASSERT_EQ(encode_ack(AckMsg{2, 9, 0}, Direction::Up, 3, ack), EncodeError::None);
  ack.fd = true;
  ack.fd_flags = kFdBrs;
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    CandumpRecorder rec(f, "vxcan0", false);
    data.timestamp_us = 1'700'000'000'001'000;
    ack.timestamp_us = 1'700'000'000'002'000;
    rec.record(data, FrameDirection::Received);
    rec.record(ack, FrameDirection::Received);
    rec.flush();
    std::fclose(f);
  }
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  EXPECT_NE(first.find(" 3E3##177010203"), std::string::npos) << first;  // candump -L's FD form
  const ToolRun r = run_tool(path);
  std::remove(path.c_str());
  EXPECT_EQ(r.status, 0) << r.err;
  const auto out = lines_of(r.out);
  ASSERT_EQ(out.size(), 2u) << r.out;
  EXPECT_NE(out[0].find("segment-data"), std::string::npos) << out[0];
  EXPECT_NE(out[0].find("idx=23"), std::string::npos) << out[0];
  EXPECT_NE(out[0].find("bytes=63"), std::string::npos) << out[0];
  EXPECT_EQ(out[0].find("MALFORMED"), std::string::npos) << out[0];
  EXPECT_NE(out[1].find("ack"), std::string::npos) << out[1];
  EXPECT_EQ(out[1].find("MALFORMED"), std::string::npos) << out[1];
}

// --node N on one bus of three control hosts: only node 2's frames, both directions, with
// its retransmission still marked; foreign frames and the other nodes' are left out.
TEST(Candecode, NodeSplitsAFleetsLog) {
  const std::string path = "/tmp/rig-candecode-node-" + std::to_string(::getpid()) + ".log";
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    CandumpRecorder rec(f, "vxcan0", false);
    std::uint64_t ts = 1'700'000'000'000'000;
    auto put = [&](CanFrame c) {
      c.timestamp_us = ts += 1000;
      rec.record(c, FrameDirection::Received);
    };
    for (std::uint8_t node : {1, 2, 3}) {
      CanFrame hb, assign;
      ASSERT_EQ(encode_heartbeat(HeartbeatMsg{.epoch = node, .peer_epoch = 9, .status = NodeStatus::Ready}, Direction::Up,
                                 node, hb),
                EncodeError::None);
      ASSERT_EQ(encode_app(ActionAssignMsg{.action_id = node, .action = route::Action::GoAhead, .state = {3, 3, route::Dir::S}},
                           Direction::Down, node, SeqHeader{1, 5}, assign),
                EncodeError::None);
      put(hb);
      put(assign);
      if (node == 2) put(assign);  // node 2's retransmission
    }
    CanFrame foreign;
    foreign.id = 0x5A2;  // ends in 2, but no rig id
    foreign.len = 1;
    put(foreign);
    rec.flush();
    std::fclose(f);
  }
  const ToolRun r = run_tool("--node 2 " + path);
  const ToolRun all = run_tool(path);
  std::remove(path.c_str());
  EXPECT_EQ(r.status, 0) << r.err;
  const auto out = lines_of(r.out);
  ASSERT_EQ(out.size(), 3u) << r.out;
  EXPECT_NE(out[0].find("212 up   n2 heartbeat epoch=2"), std::string::npos) << out[0];
  EXPECT_NE(out[1].find("102 down n2 action-assign"), std::string::npos) << out[1];
  EXPECT_EQ(out[1].find("(repeat)"), std::string::npos) << out[1];
  EXPECT_NE(out[2].find("(repeat)"), std::string::npos) << out[2];
  EXPECT_EQ(lines_of(all.out).size(), 8u) << all.out;
  const ToolRun zero = run_tool("--node 0 " + path);
  EXPECT_EQ(zero.status, 2);
  EXPECT_NE(zero.err.find("--node"), std::string::npos) << zero.err;
}

TEST(Candecode, HelpAndUsageErrors) {
  const ToolRun help = run_tool("--help");
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.out.find("usage: tools/candecode"), std::string::npos);
  const ToolRun bad = run_tool("--bogus");
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("unknown option '--bogus'"), std::string::npos) << bad.err;
  const ToolRun missing = run_tool("/nonexistent/trace.log");
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.err.find("cannot read /nonexistent/trace.log"), std::string::npos) << missing.err;
}

}  // namespace
}  // namespace rig::link
