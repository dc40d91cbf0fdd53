#include "planning_host/learn/rules.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <map>
#include <sstream>

namespace rig::learn {

void RuleSet::add(RuleLiteral lit) {
  if (std::find(literals_.begin(), literals_.end(), lit) == literals_.end())
    literals_.push_back(std::move(lit));
}

namespace {

bool term_matches(const Term& t, const std::string& value, std::string_view arg, bool tentative) {
  switch (t.kind) {
    case TermKind::Param: return value == arg;
    case TermKind::Forall: return true;
    case TermKind::Const: return tentative || value == t.name;
  }
  return false;
}

}  // namespace

std::vector<Fact> RuleSet::violations(PrimKind kind, std::string_view arg, const State& s,
                                      bool tentative) const {
  std::vector<Fact> out;
  for (const auto& lit : literals_) {
    if (lit.kind != kind) continue;
    if (!tentative && !lit.arg_const.empty() && lit.arg_const != arg) continue;
    for (const auto& f : s.facts()) {
      if (f.rel != lit.rel) continue;
      if (!term_matches(lit.a, f.a, arg, tentative)) continue;
      if (lit.rel != Rel::Holding && !term_matches(lit.b, f.b, arg, tentative)) continue;
      if (std::find(out.begin(), out.end(), f) == out.end()) out.push_back(f);
    }
  }
  return out;
}

namespace {

// Writes a literal; `param` names the argument, `vars` hands out X, Y, Z, ...
std::string literal_text(const RuleLiteral& lit, const std::string& param, bool paper,
                         std::map<std::string, std::string>& vars, int& next_var) {
  static const char* const kVarNames[] = {"X", "Y", "Z", "U", "V", "W"};
  auto var = [&](const std::string& key) {
    auto it = vars.find(key);
    if (it != vars.end()) return it->second;
    std::string n = next_var < 6 ? kVarNames[next_var] : "X" + std::to_string(next_var);
    ++next_var;
    vars[key] = n;
    return n;
  };
  std::vector<std::string> bound;
  auto term = [&](const Term& t) -> std::string {
    switch (t.kind) {
      case TermKind::Param: return (paper || !lit.arg_const.empty()) ? param : "?" + param;
      case TermKind::Const: return t.name;
      case TermKind::Forall: {
        std::string n = var(t.name);
        if (std::find(bound.begin(), bound.end(), n) == bound.end()) bound.push_back(n);
        return paper ? n : "?" + n;
      }
    }
    return "?";
  };
  std::string body = "~(" + std::string(rel_name(lit.rel)) + " " + term(lit.a);
  if (lit.rel != Rel::Holding) body += " " + term(lit.b);
  body += ")";
  std::string q;
  for (const auto& n : bound) q += paper ? "∀" + n + " " : "forall ?" + n + " ";
  return q + body;
}

}  // namespace

std::string RuleSet::describe(const Action& action) const {
  const auto prims = action.expansion();
  const auto params = action.params();
  std::map<std::string, std::string> vars;
  int next_var = 0;
  std::vector<std::string> parts;
  std::vector<std::string> head_args;
  for (std::size_t i = 0; i < prims.size(); ++i) {
    bool general = true;
    bool any = false;
    for (const auto& lit : literals_)
      if (lit.kind == prims[i].kind && (lit.arg_const.empty() || lit.arg_const == prims[i].arg)) {
        any = true;
        general = general && lit.arg_const.empty();
      }
    const std::string name = (any && general) ? params[i] : prims[i].arg;
    head_args.push_back(name);
    for (const auto& lit : literals_) {
      if (lit.kind != prims[i].kind) continue;
      if (!lit.arg_const.empty() && lit.arg_const != prims[i].arg) continue;
      // Forall variables are distinct per literal: key them by literal index and name.
      const auto idx = static_cast<std::size_t>(&lit - literals_.data());
      RuleLiteral keyed = lit;
      for (Term* t : {&keyed.a, &keyed.b})
        if (t->kind == TermKind::Forall) t->name = std::to_string(i) + ":" + std::to_string(idx) + t->name;
      parts.push_back(literal_text(keyed, name, true, vars, next_var));
    }
  }
  std::string head = action.name + "(";
  for (std::size_t i = 0; i < head_args.size(); ++i) head += (i ? " " : "") + head_args[i];
  head += ")";
  std::string body;
  for (std::size_t i = 0; i < parts.size(); ++i) body += (i ? " ∧ " : "") + parts[i];
  return head + ": " + (body.empty() ? "(no precondition learned)" : body);
}

std::string RuleSet::to_text() const {
  std::string out =
      "# rig.learn rules v1 — learned applicability conditions (PAPER.md §3.2).\n"
      "# One negated literal per line; ?name is the primitive's parameter or a variable\n"
      "# read 'for all'; plain names are objects. Load with RuleSet::load.\n";
  for (std::size_t i = 0; i < literals_.size(); ++i) {
    const auto& lit = literals_[i];
    const std::string param = lit.kind == PrimKind::Liftup ? "M" : "N";
    std::map<std::string, std::string> vars;
    int next_var = 0;
    std::string head = std::string(prim_name(lit.kind)) + "(" +
                       (lit.arg_const.empty() ? "?" + param : lit.arg_const) + ")";
    out += head + " requires " +
           literal_text(lit, lit.arg_const.empty() ? param : lit.arg_const, false, vars, next_var) +
           "\n";
  }
  return out;
}

namespace {

struct Tok {
  std::string text;
  int column;
};

std::vector<Tok> split_rule_line(std::string_view line) {
  std::vector<Tok> out;
  std::size_t i = 0;
  while (i < line.size()) {
    const char c = line[i];
    if (c == '#') break;
    if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
      continue;
    }
    if (c == '(' || c == ')' || c == '~') {
      out.push_back({std::string(1, c), static_cast<int>(i) + 1});
      ++i;
      continue;
    }
    const std::size_t s = i;
    while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i])) &&
           std::string_view("()~#").find(line[i]) == std::string_view::npos)
      ++i;
    out.push_back({std::string(line.substr(s, i - s)), static_cast<int>(s) + 1});
  }
  return out;
}

}  // namespace

std::variant<RuleSet, ParseError> RuleSet::parse(std::string_view text, std::string_view file) {
  RuleSet rules;
  std::istringstream in{std::string(text)};
  std::string raw;
  for (int line_no = 1; std::getline(in, raw); ++line_no) {
    const auto t = split_rule_line(raw);
    if (t.empty()) continue;
    std::size_t k = 0;
    auto err = [&](std::size_t at, std::string msg) {
      const Tok& tok = at < t.size() ? t[at] : t.back();
      return ParseError{std::string(file), line_no, tok.column, at < t.size() ? tok.text : "",
                        std::move(msg)};
    };
    auto expect = [&](std::string_view s) { return k < t.size() && t[k].text == s; };
    RuleLiteral lit;
    if (expect("liftup")) lit.kind = PrimKind::Liftup;
    else if (expect("release")) lit.kind = PrimKind::Release;
    else return err(k, "expected 'liftup' or 'release'");
    ++k;
    if (!expect("(")) return err(k, "expected '('");
    ++k;
    if (k >= t.size()) return err(k, "expected a parameter or object");
    std::string param;
    if (t[k].text.size() > 1 && t[k].text[0] == '?') param = t[k].text;
    else if (is_object_name(t[k].text)) lit.arg_const = t[k].text;
    else return err(k, "expected ?param or an object name");
    ++k;
    if (!expect(")")) return err(k, "expected ')'");
    ++k;
    if (!expect("requires")) return err(k, "expected 'requires'");
    ++k;
    std::vector<std::string> bound;
    while (expect("forall")) {
      ++k;
      if (k >= t.size() || t[k].text.size() < 2 || t[k].text[0] != '?')
        return err(k, "expected ?variable after forall");
      bound.push_back(t[k].text);
      ++k;
    }
    if (!expect("~")) return err(k, "expected '~' (literals are negated)");
    ++k;
    if (!expect("(")) return err(k, "expected '('");
    ++k;
    if (expect("AT")) lit.rel = Rel::At;
    else if (expect("ON")) lit.rel = Rel::On;
    else if (expect("HOLDING")) lit.rel = Rel::Holding;
    else return err(k, "unknown relation (expected AT, ON or HOLDING)");
    ++k;
    const int arity = lit.rel == Rel::Holding ? 1 : 2;
    for (int n = 0; n < arity; ++n) {
      if (k >= t.size() || t[k].text == ")") return err(k, "missing term");
      const std::string& s = t[k].text;
      Term term;
      if (s[0] == '?') {
        if (s == param) term.kind = TermKind::Param;
        else if (std::find(bound.begin(), bound.end(), s) != bound.end()) term = {TermKind::Forall, s.substr(1)};
        else return err(k, "variable " + s + " is neither the parameter nor bound by forall");
      } else if (!lit.arg_const.empty() && s == lit.arg_const) {
        term.kind = TermKind::Param;
      } else if (is_object_name(s)) {
        term = {TermKind::Const, s};
      } else {
        return err(k, "bad term");
      }
      (n == 0 ? lit.a : lit.b) = term;
      ++k;
    }
    if (!expect(")")) return err(k, "expected ')'");
    ++k;
    if (k != t.size()) return err(k, "unexpected text after the literal");
    rules.add(lit);
  }
  return rules;
}

std::variant<RuleSet, ParseError> RuleSet::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) return ParseError{path, 0, 0, path, "cannot read rules file"};
  std::stringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), path);
}

}  // namespace rig::learn
