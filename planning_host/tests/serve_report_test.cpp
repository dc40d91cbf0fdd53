// `planning_host serve --report`: the document tests/e2e/check_run.py and tools/demo read —
// its fields, their order and their numbers as the command has always written them; and
// text from files (a history finding's reason, the unreachable reason) escaped.
#include <gtest/gtest.h>

#include <cstdio>

#include "planning_host/serve_report.hpp"
#include "util/json_text.hpp"

namespace rig::planning {
namespace {

using json::Json;

route::RouteMap etl() { return std::get<route::RouteMap>(route::RouteMap::load(RIG_MAPS_DIR "/etl1975.map")); }

HistoryMap one_finding() {
  HistoryMap h;
  h.record({.cell = {7, 9}, .from = {3, 9, route::Dir::E}, .along_lo = 2, .along_hi = 4,
            .reason = route::FailReason::Obstacle, .distance_m = 1.5, .when = "2026-12-25T11:00:00Z", .source = "exec"});
  return h;
}

struct ServedState {
  Planner planner{etl(), one_finding(), PlannerConfig{}, [] { return std::string("2026-12-25T11:00:00Z"); }};
  PlannerLinkServer server{planner, nullptr, nullptr};
  link::SessionSnapshot session;
  link::SocketCanCounters transport;
  ServedState() {
    EXPECT_FALSE(server.begin({3, 3, route::Dir::S}, {15, 9, route::Dir::E}, {}));
    server.on_message(link::ActionRequestMsg{.want = 2, .free_slots = 2});
    auto& c = session.counters;
    c.frames_sent = 40;
    c.frames_retransmitted = 2;
    c.frames_received = 38;
    c.messages_delivered = 12;
    c.duplicates_dropped = 1;
    c.link_up = 1;
    c.auth_sent = 40;
    c.auth_verified = 38;
    c.frame_errors[static_cast<std::size_t>(link::FrameError::BadMac)] = 3;
    transport.frames_sent = 80;
    transport.frames_received = 76;
    transport.error_frames_received = 2;
    transport.error_classes[static_cast<std::size_t>(link::CanErrorClass::BusOff)] = 1;
    transport.error_classes[static_cast<std::size_t>(link::CanErrorClass::Restarted)] = 1;
  }
};

// What the report was before it was built with nlohmann, with the state above, byte for
// byte (the layout, not the content, has changed since: nlohmann's indentation).
const char* const kReport = R"json({
  "outcome": "goal",
  "goal": "S(15,9,E)",
  "present": "S(3,3,S)",
  "elapsed_s": 12.3457,
  "unreachable_reason": "",
  "planner": {"requests": 1, "assigns_sent": 0, "assigns_resent": 0, "reports": 0, "failures": 0, "duplicate_reports": 0, "cancels_sent": 0, "cancelled": 0, "peer_restarts": 0, "resyncs": 0, "global_expansions": GLOBAL},
  "history": [{"x": 7, "y": 9, "from": "S(3,9,E)", "along": [2, 4], "reason": "obstacle"}],
  "transport": {"frames_sent": 80, "send_would_block": 0, "send_failed": 0, "receive_failed": 0, "frames_received": 76, "error_frames": 2, "error_classes": {"bus-off": 1, "restarted": 1}, "controller_rx_overflows": 0, "dropped_by_kernel": 0},
  "wire_ids": {"1": 1, "2": 2},
  "link": {"frames_sent": 40, "frames_retransmitted": 2, "frames_received": 38, "messages_delivered": 12, "duplicates_dropped": 1, "link_up": 1, "link_down": 0, "peer_restarts": 0, "auth_sent": 40, "auth_verified": 38, "frame_errors": {"bad-mac": 3}}
}
)json";

TEST(ServeReport, FieldsOrderAndNumbersAsTheCommandWroteThem) {
  ServedState r;
  const std::string text = serve_report_json("goal", r.planner, r.server, r.session, r.transport, 12.345678);
  std::string expected = kReport;
  expected.replace(expected.find("GLOBAL"), 6, std::to_string(r.planner.global_expansions()));
  const Json got = Json::parse(text, nullptr, false);
  ASSERT_FALSE(got.is_discarded()) << text;
  EXPECT_EQ(got, Json::parse(expected)) << text;  // ordered_json: the order of the fields too
}

}  // namespace
}  // namespace rig::planning
