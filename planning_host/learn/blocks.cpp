#include "planning_host/learn/blocks.hpp"

#include <algorithm>
#include <cctype>

namespace rig::learn {

std::string_view rel_name(Rel r) {
  switch (r) {
    case Rel::At: return "AT";
    case Rel::On: return "ON";
    case Rel::Holding: return "HOLDING";
  }
  return "?";
}

std::string Fact::to_string() const {
  std::string s = "(";
  s += rel_name(rel);
  s += ' ';
  s += a;
  if (!b.empty()) {
    s += ' ';
    s += b;
  }
  s += ')';
  return s;
}

bool State::has(const Fact& f) const {
  return std::find(facts_.begin(), facts_.end(), f) != facts_.end();
}

void State::add(const Fact& f) {
  if (!has(f)) facts_.push_back(f);
}

void State::remove(const Fact& f) {
  facts_.erase(std::remove(facts_.begin(), facts_.end(), f), facts_.end());
}

std::optional<std::string> State::held() const {
  for (const auto& f : facts_)
    if (f.rel == Rel::Holding) return f.a;
  return std::nullopt;
}

std::optional<Fact> State::support_of(std::string_view block) const {
  for (const auto& f : facts_)
    if (f.rel != Rel::Holding && f.a == block) return f;
  return std::nullopt;
}

std::optional<std::string> State::on_top_of(std::string_view object) const {
  for (const auto& f : facts_)
    if (f.rel != Rel::Holding && f.b == object) return f.a;
  return std::nullopt;
}

std::vector<Fact> State::mentioning(std::string_view name) const {
  std::vector<Fact> out;
  for (const auto& f : facts_)
    if (f.mentions(name)) out.push_back(f);
  return out;
}

std::vector<std::string> State::blocks() const {
  std::vector<std::string> out;
  auto note = [&](const std::string& n) {
    if (std::find(out.begin(), out.end(), n) == out.end()) out.push_back(n);
  };
  for (const auto& f : facts_) {
    note(f.a);
    if (f.rel == Rel::On) note(f.b);
  }
  return out;
}

bool State::is_place(std::string_view name) const {
  for (const auto& f : facts_)
    if (f.rel == Rel::At && f.b == name) return true;
  return false;
}

std::string State::to_string() const {
  std::string s;
  for (const auto& f : facts_) {
    if (!s.empty()) s += ' ';
    s += f.to_string();
  }
  return s;
}

std::string_view prim_name(PrimKind k) { return k == PrimKind::Liftup ? "liftup" : "release"; }

std::string Primitive::to_string() const {
  std::string s{prim_name(kind)};
  s += '(';
  if (anywhere()) {
    for (std::size_t i = 0; i < excluded.size(); ++i) {
      if (i) s += ' ';
      s += '~';
      s += excluded[i];
    }
  } else {
    s += arg;
  }
  s += ')';
  return s;
}

std::vector<Primitive> Action::expansion() const {
  if (name == "puton") return {Primitive::liftup(args.at(0)), Primitive::release(args.at(1))};
  if (name == "liftup") return {Primitive::liftup(args.at(0))};
  return {Primitive::release(args.at(0))};
}

std::vector<std::string> Action::params() const {
  if (name == "puton") return {"M", "N"};
  if (name == "liftup") return {"M"};
  return {"N"};
}

std::string Action::to_string() const {
  std::string s = name + "(";
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (i) s += ' ';
    s += args[i];
  }
  return s + ")";
}

bool is_object_name(std::string_view s) {
  if (s.empty() || !std::isalnum(static_cast<unsigned char>(s[0]))) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
}

namespace {

bool is_word_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
}

}  // namespace

std::variant<std::vector<Action>, ParseError> parse_goal(std::string_view text) {
  std::vector<Action> out;
  std::size_t i = 0;
  auto err = [&](std::size_t at, std::string token, std::string msg) {
    return ParseError{"", 1, static_cast<int>(at) + 1, std::move(token), std::move(msg)};
  };
  auto skip = [&](bool commas) {
    while (i < text.size() && (std::isspace(static_cast<unsigned char>(text[i])) ||
                               text[i] == ';' || (commas && text[i] == ',')))
      ++i;
  };
  for (skip(false); i < text.size(); skip(false)) {
    const std::size_t start = i;
    while (i < text.size() && is_word_char(text[i])) ++i;
    std::string name{text.substr(start, i - start)};
    if (name.empty()) return err(start, std::string(1, text[start]), "expected an action name");
    int arity = name == "puton" ? 2 : (name == "liftup" || name == "release") ? 1 : -1;
    if (arity < 0)
      return err(start, name, "unknown action (expected puton, liftup or release)");
    if (i >= text.size() || text[i] != '(')
      return err(i, i < text.size() ? std::string(1, text[i]) : "", "expected '(' after " + name);
    ++i;
    Action a{name, {}};
    for (;;) {
      skip(true);
      if (i >= text.size()) return err(i, "", "missing ')' for " + name);
      if (text[i] == ')') {
        ++i;
        break;
      }
      const std::size_t arg_start = i;
      while (i < text.size() && is_word_char(text[i])) ++i;
      std::string arg{text.substr(arg_start, i - arg_start)};
      if (!is_object_name(arg))
        return err(arg_start, arg.empty() ? std::string(1, text[arg_start]) : arg,
                   "expected an object name");
      a.args.push_back(arg);
    }
    if (static_cast<int>(a.args.size()) != arity)
      return err(start, a.to_string(),
                 name + " takes " + std::to_string(arity) + " argument(s), got " +
                     std::to_string(a.args.size()));
    if (name == "puton" && a.args[0] == a.args[1])
      return err(start, a.to_string(), "puton needs two different objects");
    out.push_back(std::move(a));
  }
  if (out.empty()) return err(0, "", "empty goal");
  return out;
}

std::variant<Primitive, ParseError> parse_primitive(std::string_view text) {
  auto err = [&](std::size_t at, std::string msg) {
    const std::size_t end = std::min(text.size(), at + 1);
    return ParseError{"", 1, static_cast<int>(at) + 1, std::string(text.substr(at, end - at)), std::move(msg)};
  };
  const std::size_t open = text.find('(');
  if (open == std::string_view::npos || text.empty() || text.back() != ')')
    return ParseError{"", 1, 1, std::string(text), "expected liftup(X) or release(Y) or release(~P ...)"};
  const std::string_view name = text.substr(0, open);
  const std::string_view inner = text.substr(open + 1, text.size() - open - 2);
  if (name != "liftup" && name != "release")
    return ParseError{"", 1, 1, std::string(name), "unknown primitive (expected liftup or release)"};
  Primitive p{name == "liftup" ? PrimKind::Liftup : PrimKind::Release, {}, {}};
  std::size_t i = 0;
  bool negated_list = false;
  while (i < inner.size()) {
    if (inner[i] == ' ') {
      ++i;
      continue;
    }
    const bool neg = inner[i] == '~';
    if (neg) ++i;
    const std::size_t start = i;
    while (i < inner.size() && inner[i] != ' ') ++i;
    const std::string_view word = inner.substr(start, i - start);
    if (!is_object_name(word)) return err(open + 1 + start, "expected an object name");
    if (neg) {
      if (p.kind != PrimKind::Release || !p.arg.empty()) return err(open + start, "'~' only in release(~P ...)");
      negated_list = true;
      p.excluded.emplace_back(word);
    } else {
      if (negated_list || !p.arg.empty()) return err(open + 1 + start, "one argument only");
      p.arg = std::string(word);
    }
  }
  if (p.arg.empty() && !negated_list) return err(open, "missing argument");
  return p;
}

}  // namespace rig::learn
