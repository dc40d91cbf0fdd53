#include "planning_host/learn/executor_text.hpp"

namespace rig::learn {

bool TextProtocolExecutor::try_primitive(const Primitive& p) {
  const auto answer = channel_("try " + p.to_string());
  if (!answer) {
    ++unanswered_;
    return false;
  }
  if (*answer == "ok") return true;
  if (*answer != "fail") ++malformed_;
  return false;
}

State TextProtocolExecutor::observe() {
  const auto answer = channel_("observe");
  if (!answer) {
    ++unanswered_;
    return last_;
  }
  constexpr std::string_view kPrefix = "facts";
  if (answer->rfind(kPrefix, 0) != 0) {
    ++malformed_;
    return last_;
  }
  auto facts = parse_facts(std::string_view(*answer).substr(kPrefix.size()));
  if (std::holds_alternative<ParseError>(facts)) {
    ++malformed_;
    return last_;
  }
  last_ = State(std::get<std::vector<Fact>>(facts));
  return last_;
}

std::string serve_text_request(BlocksWorld& world, std::string_view request) {
  if (request == "observe") {
    const std::string facts = world.state().to_string();
    return facts.empty() ? "facts" : "facts " + facts;
  }
  constexpr std::string_view kTry = "try ";
  if (request.rfind(kTry, 0) != 0) return "error unknown request (expected 'try <primitive>' or 'observe')";
  auto p = parse_primitive(request.substr(kTry.size()));
  if (const auto* e = std::get_if<ParseError>(&p)) return "error " + e->to_string();
  return world.execute(std::get<Primitive>(p)) ? "ok" : "fail";
}

}  // namespace rig::learn
