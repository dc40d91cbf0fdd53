// fuzz_operator_command: the operator console's commands (planning_host/operator_command.cpp)
// as the console's HTTP threads take them, then as the planner's safe point answers them.
// Each line of the input (at most kMaxLines) is a command line from a browser or
// tools/operator. Oracles: a line that parses prints (to_text) as a line that parses to
// the same command; one that does not parse gets a non-empty error and never reaches the
// planner; a parsed command given to PlannerLinkServer::operate on a live §3.1 planner
// (with --ask-operator, and the paper's failure reported first so a question is open)
// is answered accepted or refused with a non-empty text, and the planner stays consistent
// (never more handed actions than the link allows, its trace only grows).
#include <string>
#include <string_view>
#include <variant>

#include "fuzz/fuzz_input.hpp"
#include "planning_host/link_server.hpp"

using namespace rig::planning;

namespace {

constexpr int kMaxLines = 12;

const rig::route::RouteMap& etl() {
  static const auto map = std::get<rig::route::RouteMap>(rig::route::RouteMap::load(RIG_MAPS_DIR "/etl1975.map"));
  return map;
}


struct Rig {
  PlannerConfig config = [] {
    PlannerConfig c;
    c.ask_operator = true;
    return c;
  }();
  Planner planner{etl(), HistoryMap{}, config, [] { return std::string("2026-12-17T00:00:00Z"); }};
  PlannerLinkServer server{planner, nullptr, nullptr};
  Rig(bool failed) {
    server.begin({3, 3, rig::route::Dir::S}, {15, 9, rig::route::Dir::E}, {});
    server.on_message(rig::link::ActionRequestMsg{.want = 8, .free_slots = 8});
    if (!failed) return;
    server.on_message(rig::link::ExecReportMsg{.action_id = 1, .dp_dy = 6, .heading = rig::route::Dir::S});
    server.on_message(rig::link::ExecReportMsg{.action_id = 2, .heading = rig::route::Dir::E});
    server.on_message(rig::link::ExecReportMsg{.action_id = 3, .reason = rig::route::FailReason::Obstacle,
                                               .heading = rig::route::Dir::E, .displacement_cm = 142});
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  rig::fuzz::FuzzInput in(data, size);
  Rig rig((in.u8() & 1) != 0);  // the first byte: with the paper's failure reported (a question open) or not
  const std::string_view text = in.rest();
  std::size_t pos = 0;
  for (int n = 0; n < kMaxLines && pos <= text.size(); ++n) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    const std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    const auto parsed = parse_operator_command(line);
    if (const auto* err = std::get_if<std::string>(&parsed)) {
      RIG_FUZZ_CHECK(!err->empty());
      continue;
    }
    const OperatorCommand& c = std::get<OperatorCommand>(parsed);
    const std::string canonical = to_text(c);
    const auto back = parse_operator_command(canonical);
    RIG_FUZZ_CHECK(std::holds_alternative<OperatorCommand>(back));
    RIG_FUZZ_CHECK(std::get<OperatorCommand>(back) == c);
    RIG_FUZZ_CHECK(to_text(std::get<OperatorCommand>(back)) == canonical);
    const std::size_t trace_before = rig.planner.trace().size();
    const OperatorAnswer a = rig.server.operate(c);
    RIG_FUZZ_CHECK(!a.text.empty());
    RIG_FUZZ_CHECK(rig.planner.trace().size() >= trace_before);
    RIG_FUZZ_CHECK(rig.server.handed() <= rig::link::kMaxUnreportedActions);
    rig.server.on_message(rig::link::ActionRequestMsg{.want = 4, .free_slots = 4});
    rig.server.pump(0);
  }
  return 0;
}
