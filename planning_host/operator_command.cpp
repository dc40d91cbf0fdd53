#include "planning_host/operator_command.hpp"

#include <algorithm>
#include <charconv>
#include <optional>
#include <vector>

#include "planning_host/route_domain.hpp"

namespace rig::planning {

namespace {

std::vector<std::string_view> words_of(std::string_view text) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && (text[i] == ' ' || text[i] == '\t')) ++i;
    std::size_t j = i;
    while (j < text.size() && text[j] != ' ' && text[j] != '\t') ++j;
    if (j > i) out.push_back(text.substr(i, j - i));
    i = j;
  }
  return out;
}

std::string quoted(std::string_view s) { return "'" + std::string(s) + "'"; }

bool printable(std::string_view s) {
  return std::all_of(s.begin(), s.end(), [](char c) {
    const auto u = static_cast<unsigned char>(c);
    return u >= 0x20 && u < 0x7f;
  });
}

bool known_name(const std::vector<std::string>& names, std::string_view n) {
  return std::find(names.begin(), names.end(), n) != names.end();
}

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

const std::vector<std::string>& rule_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    const RouteRuleBook book = standard_rules();  // kept alive: rules() is a reference into it
    for (const auto& r : book.rules()) v.push_back(r.name);
    return v;
  }();
  return names;
}

using Parsed = std::variant<OperatorCommand, std::string>;
Parsed parse_unnamed(std::string_view text);  // one command without its robot's name

Parsed need_args(std::string_view verb, std::size_t got, std::string_view form) {
  return std::string(verb) + ": expected '" + std::string(form) + "', got " + std::to_string(got) +
         " argument" + (got == 1 ? "" : "s");
}

Parsed parse_cell_command(OperatorVerb verb, const std::vector<std::string_view>& w) {
  if (w.size() != 2) return need_args(w[0], w.size() - 1, std::string(w[0]) + " X,Y");
  const auto c = route::parse_cell(w[1]);
  if (!c) return std::string(w[0]) + ": 'X,Y' expected, got " + quoted(w[1]);
  return OperatorCommand{.verb = verb, .cell = *c};
}

Parsed parse_rule_command(const std::vector<std::string_view>& w) {
  if (w.size() != 3 || (w[1] != "remove" && w[1] != "restore"))
    return std::string("rule: expected 'rule remove NAME' or 'rule restore NAME'");
  if (!known_name(rule_names(), w[2]))
    return "rule " + std::string(w[1]) + ": no standard rule " + quoted(w[2]) + " (rules: " + joined(rule_names()) + ")";
  return OperatorCommand{.verb = w[1] == "remove" ? OperatorVerb::RuleRemove : OperatorVerb::RuleRestore,
                         .name = std::string(w[2])};
}

Parsed parse_answer(const std::vector<std::string_view>& w) {
  if (w.size() != 3) return need_args(w[0], w.size() - 1, "answer N CHOICE");
  std::uint32_t n = 0;
  const auto* end = w[1].data() + w[1].size();
  const auto r = std::from_chars(w[1].data(), end, n);
  if (r.ec != std::errc() || r.ptr != end || n == 0)
    return "answer: question number N >= 1 expected, got " + quoted(w[1]);
  return OperatorCommand{.verb = OperatorVerb::Answer, .name = std::string(w[2]), .question = n};
}

Parsed parse_named(OperatorVerb verb, const std::vector<std::string_view>& w,
                   const std::vector<std::string>& names) {
  if (w.size() != 2) return need_args(w[0], w.size() - 1, std::string(w[0]) + " NAME");
  if (!known_name(names, w[1]))
    return std::string(w[0]) + ": unknown " + quoted(w[1]) + " (one of " + joined(names) + ")";
  return OperatorCommand{.verb = verb, .name = std::string(w[1])};
}

Parsed parse_bare(OperatorVerb verb, const std::vector<std::string_view>& w) {
  if (w.size() != 1) return std::string(w[0]) + ": takes no arguments, got " + quoted(w[1]);
  return OperatorCommand{.verb = verb};
}

}  // namespace

std::string_view operator_command_usage() {
  return "status | pause | resume | block X,Y | unblock X,Y | goal X,Y,D | criterion NAME | "
         "rule remove NAME | rule restore NAME | cancel | mode full|stream | answer N CHOICE | quit; "
         "for a fleet's robot: NAME: COMMAND";
}

namespace {

bool name_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.';
}

// "NAME: rest" or "NAME:rest" (a fleet's robot first); no ':' in the first word: no name.
std::optional<std::string> take_robot_name(std::string_view& text, std::string& robot) {
  std::size_t i = 0;
  while (i < text.size() && (text[i] == ' ' || text[i] == '\t')) ++i;
  std::size_t j = i;
  while (j < text.size() && text[j] != ' ' && text[j] != '\t' && text[j] != ':') ++j;
  if (j >= text.size() || text[j] != ':') return std::nullopt;
  const std::string_view name = text.substr(i, j - i);
  if (name.empty()) return std::string("robot name expected before ':', got none");
  if (!std::all_of(name.begin(), name.end(), name_char))
    return "robot name " + quoted(name) + ": letters, digits, '_', '-', '.' only";
  robot = std::string(name);
  text.remove_prefix(j + 1);
  return std::nullopt;
}

}  // namespace

std::variant<OperatorCommand, std::string> parse_operator_command(std::string_view text) {
  if (text.size() > kMaxOperatorCommandBytes)
    return "command too long: " + std::to_string(text.size()) + " bytes (at most " +
           std::to_string(kMaxOperatorCommandBytes) + ")";
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.remove_suffix(1);
  if (!printable(text)) return std::string("command has a control or non-ASCII character");
  std::string robot;
  if (auto err = take_robot_name(text, robot)) return *err;
  auto parsed = parse_unnamed(text);
  if (auto* c = std::get_if<OperatorCommand>(&parsed)) c->robot = std::move(robot);
  else if (!robot.empty()) return "robot " + robot + ": " + std::get<std::string>(parsed);
  return parsed;
}

namespace {

Parsed parse_unnamed(std::string_view text) {
  const auto w = words_of(text);
  if (w.empty()) return "empty command (one of: " + std::string(operator_command_usage()) + ")";
  const std::string_view v = w[0];
  if (v == "status") return parse_bare(OperatorVerb::Status, w);
  if (v == "pause") return parse_bare(OperatorVerb::Pause, w);
  if (v == "resume") return parse_bare(OperatorVerb::Resume, w);
  if (v == "cancel") return parse_bare(OperatorVerb::Cancel, w);
  if (v == "quit") return parse_bare(OperatorVerb::Quit, w);
  if (v == "block") return parse_cell_command(OperatorVerb::Block, w);
  if (v == "unblock") return parse_cell_command(OperatorVerb::Unblock, w);
  if (v == "goal") {
    if (w.size() != 2) return need_args(v, w.size() - 1, "goal X,Y,D");
    const auto s = route::parse_state(w[1]);
    if (!s) return "goal: 'X,Y,D' (D one of N,E,S,W) expected, got " + quoted(w[1]);
    return OperatorCommand{.verb = OperatorVerb::Goal, .goal = *s};
  }
  if (v == "criterion") return parse_named(OperatorVerb::Criterion, w, criterion_names());
  if (v == "mode") return parse_named(OperatorVerb::Mode, w, {"full", "stream"});
  if (v == "rule") return parse_rule_command(w);
  if (v == "answer") return parse_answer(w);
  return "unknown command " + quoted(v) + " (one of: " + std::string(operator_command_usage()) + ")";
}

}  // namespace

std::string to_text(const OperatorCommand& c) {
  if (!c.robot.empty()) {
    OperatorCommand unnamed = c;
    unnamed.robot.clear();
    return c.robot + ": " + to_text(unnamed);
  }
  const auto cell = [&] { return std::to_string(c.cell.x) + "," + std::to_string(c.cell.y); };
  switch (c.verb) {
    case OperatorVerb::Status: return "status";
    case OperatorVerb::Pause: return "pause";
    case OperatorVerb::Resume: return "resume";
    case OperatorVerb::Cancel: return "cancel";
    case OperatorVerb::Quit: return "quit";
    case OperatorVerb::Block: return "block " + cell();
    case OperatorVerb::Unblock: return "unblock " + cell();
    case OperatorVerb::Goal:
      return "goal " + std::to_string(c.goal.x) + "," + std::to_string(c.goal.y) + "," + route::dir_letter(c.goal.dir);
    case OperatorVerb::Criterion: return "criterion " + c.name;
    case OperatorVerb::RuleRemove: return "rule remove " + c.name;
    case OperatorVerb::RuleRestore: return "rule restore " + c.name;
    case OperatorVerb::Mode: return "mode " + c.name;
    case OperatorVerb::Answer: return "answer " + std::to_string(c.question) + " " + c.name;
  }
  return "status";
}

bool changes_plan(OperatorVerb v) { return v != OperatorVerb::Status; }

}  // namespace rig::planning
