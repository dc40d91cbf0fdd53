// --trace-json (TRACE.md): one event of every type, written exactly as the documented
// schema and the readers (tools/render_run, the console, tests/e2e) expect it: the field
// names and their order, one event per line, numbers to 6 significant digits; strings from
// files and the operator escaped, bytes that are not UTF-8 replaced.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "planning_host/trace.hpp"

namespace rig::planning {
namespace {

using route::Action;
using route::Dir;

std::vector<TraceEvent> one_of_each() {
  std::vector<TraceEvent> t;
  TraceEvent p{.type = TraceType::Possibilities, .state = {3, 3, Dir::S}, .other = route::State{15, 9, Dir::E}};
  p.ranked.push_back({.rule = "go-ahead", .action = Action::GoAhead, .state = {3, 6, Dir::S}, .enters = {3, 4},
                      .reached = {3, 6, Dir::S}, .score = {{12.0, 0.5, 1.0 / 3.0}}});
  p.ranked.push_back({.rule = "turn-left", .action = Action::TurnLeft, .state = {3, 3, Dir::E}, .enters = {4, 3},
                      .reached = {7, 3, Dir::E}, .score = {{1234567.0, 2.0, 0.000012345678}}});
  t.push_back(p);
  t.push_back({.type = TraceType::DeqPPush, .state = {3, 3, Dir::S}});
  t.push_back({.type = TraceType::DeqPPush, .state = {3, 6, Dir::S}, .other = route::State{3, 3, Dir::S},
               .action = Action::GoAhead});
  t.push_back({.type = TraceType::Transfer, .state = {3, 3, Dir::S}, .other = route::State{3, 6, Dir::S},
               .action = Action::GoAhead, .id = 1});
  TraceEvent x{.type = TraceType::Exec, .state = {3, 6, Dir::E}, .action = Action::GoAhead, .id = 3, .ok = false};
  x.report = {.ok = false, .reason = route::FailReason::Obstacle, .last_decision_point = {3, 9}, .heading = Dir::E,
              .distance_since_dp_m = 0.61234567, .position_trusted = true};
  t.push_back(x);
  t.push_back({.type = TraceType::Estimate,
               .estimate = StateEstimate{.from = {3, 9, Dir::E}, .along_lo = 2, .along_hi = 4, .along_best = 3}});
  t.push_back({.type = TraceType::History,
               .finding = HistoryEntry{.cell = {7, 9}, .from = {3, 9, Dir::E}, .along_lo = 2, .along_hi = 4,
                                       .reason = route::FailReason::Obstacle, .distance_m = 1.5,
                                       .when = "2026-12-25T11:00:00Z", .source = "exec"}});
  t.push_back({.type = TraceType::Backtrack, .state = {5, 9, Dir::E}});
  t.push_back({.type = TraceType::Cancel, .id = 4, .note = "requested: \"operator\" said so\\"});
  t.push_back({.type = TraceType::Replan, .state = {5, 9, Dir::E}, .note = "failed execution"});
  t.push_back({.type = TraceType::Operator, .note = "pause: by the operator"});
  t.push_back({.type = TraceType::Goal, .state = {15, 9, Dir::E}});
  t.push_back({.type = TraceType::Unreachable, .note = "no route"});
  OperatorQuestion q{.id = 1, .kind = "wide-estimate", .text = "where is it?", .choices = {"5,9,E", "6,9,E", "retry"},
                     .automatic = "5,9,E"};
  t.push_back({.type = TraceType::Question, .state = {3, 9, Dir::E}, .question = q});
  t.push_back({.type = TraceType::Answer, .state = {6, 9, Dir::E}, .question = q, .note = "6,9,E"});
  return t;
}

// The document as written before it was built with nlohmann (string concatenation,
// "%.6g" numbers), byte for byte but for one number form: %g wrote 1234567 as 1.23457e+06,
// the same number that is now 1234570.
const char* const kOneOfEach =
    R"([
  {"seq":0,"type":"possibilities","state":{"x":3,"y":3,"dir":"S"},"subgoal":{"x":15,"y":9,"dir":"E"},"ranked":[{"rule":"go-ahead","action":"go-ahead","state":{"x":3,"y":6,"dir":"S"},"enters":[3,4],"reached":{"x":3,"y":6,"dir":"S"},"score":[12,0.5,0.333333]},{"rule":"turn-left","action":"turn-left","state":{"x":3,"y":3,"dir":"E"},"enters":[4,3],"reached":{"x":7,"y":3,"dir":"E"},"score":[1234570,2,1.23457e-05]}]},
  {"seq":1,"type":"deq_p_push","state":{"x":3,"y":3,"dir":"S"},"action":null,"from":null},
  {"seq":2,"type":"deq_p_push","state":{"x":3,"y":6,"dir":"S"},"action":"go-ahead","from":{"x":3,"y":3,"dir":"S"}},
  {"seq":3,"type":"transfer","id":1,"state":{"x":3,"y":3,"dir":"S"},"action":"go-ahead","target":{"x":3,"y":6,"dir":"S"}},
  {"seq":4,"type":"exec","id":3,"state":{"x":3,"y":6,"dir":"E"},"action":"go-ahead","result":"fail","reason":"obstacle","last_decision_point":[3,9],"heading":"E","distance_m":0.612346,"position_trusted":true},
  {"seq":5,"type":"estimate","estimate":{"from":{"x":3,"y":9,"dir":"E"},"along":[2,4],"best":{"x":6,"y":9,"dir":"E"},"low":{"x":5,"y":9,"dir":"E"},"high":{"x":7,"y":9,"dir":"E"},"trusted":true,"text":"S(?,9,E) x in [5,7]"}},
  {"seq":6,"type":"history","finding":{"cell":[7,9],"from":{"x":3,"y":9,"dir":"E"},"along":[2,4],"reason":"obstacle","distance_m":1.5,"when":"2026-12-25T11:00:00Z","source":"exec"}},
  {"seq":7,"type":"backtrack","state":{"x":5,"y":9,"dir":"E"}},
  {"seq":8,"type":"cancel","id":4,"note":"requested: \"operator\" said so\\"},
  {"seq":9,"type":"replan","state":{"x":5,"y":9,"dir":"E"},"note":"failed execution"},
  {"seq":10,"type":"operator","note":"pause: by the operator"},
  {"seq":11,"type":"goal","state":{"x":15,"y":9,"dir":"E"}},
  {"seq":12,"type":"unreachable","note":"no route"},
  {"seq":13,"type":"question","state":{"x":3,"y":9,"dir":"E"},"id":1,"kind":"wide-estimate","text":"where is it?","choices":["5,9,E","6,9,E","retry"],"automatic":"5,9,E"},
  {"seq":14,"type":"answer","id":1,"kind":"wide-estimate","choice":"6,9,E","automatic":"5,9,E","state":{"x":6,"y":9,"dir":"E"}}
]
)";

TEST(TraceJson, EveryEventTypeAsDocumented) {
  EXPECT_EQ(to_json(one_of_each()), kOneOfEach);
  EXPECT_EQ(to_json({}), "[\n]\n");
}

// Strings come from files and the operator: control characters are escaped, and bytes that
// are not UTF-8 (a history file's when=) become U+FFFD instead of breaking the document.
TEST(TraceJson, StringsFromFilesAreEscapedAndTheDocumentStaysValid) {
  TraceEvent e{.type = TraceType::History,
               .finding = HistoryEntry{.cell = {7, 9}, .from = {3, 9, Dir::E}, .when = "2026\t\x01\xff", .source = "é"}};
  const std::string text = to_json({e});
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << text;
  EXPECT_EQ(j[0]["finding"]["when"], "2026\t\x01\xef\xbf\xbd");
  EXPECT_EQ(j[0]["finding"]["source"], "é");
}

}  // namespace
}  // namespace rig::planning
