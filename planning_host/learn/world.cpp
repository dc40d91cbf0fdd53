#include "planning_host/learn/world.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>

namespace rig::learn {

const char* const kFig4WorldText =
    "; PAPER.md Fig. 4: B on place 1 under A, D on place 2 under C; place 3 is free\n"
    "places 1 2 3\n"
    "(AT B 1) (ON A B) (AT D 2) (ON C D)\n";

namespace {

struct Token {
  std::string text;
  int column = 0;  // 1-based
};

// Splits a line into words and single '(' ')' characters; drops comments.
std::vector<Token> tokenize(std::string_view line) {
  std::vector<Token> out;
  std::size_t i = 0;
  while (i < line.size()) {
    const char c = line[i];
    if (c == ';' || c == '#') break;
    if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
      continue;
    }
    if (c == '(' || c == ')') {
      out.push_back({std::string(1, c), static_cast<int>(i) + 1});
      ++i;
      continue;
    }
    const std::size_t start = i;
    while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i])) &&
           line[i] != '(' && line[i] != ')' && line[i] != ';' && line[i] != '#')
      ++i;
    out.push_back({std::string(line.substr(start, i - start)), static_cast<int>(start) + 1});
  }
  return out;
}

struct PlacedFact {
  Fact fact;
  int line = 0;
  int column = 0;
  std::string token;  // the fact as written, for errors
};

// Facts on one line: "(AT B 1) (ON A B)". Errors name the line, column and token.
std::variant<std::vector<PlacedFact>, ParseError> parse_fact_tokens(const std::vector<Token>& toks,
                                                                    int line_no, const std::string& fname) {
  auto err = [&](int line, int col, std::string token, std::string msg) {
    return ParseError{fname, line, col, std::move(token), std::move(msg)};
  };
  std::vector<PlacedFact> facts;
  for (std::size_t k = 0; k < toks.size();) {
    if (toks[k].text != "(")
      return err(line_no, toks[k].column, toks[k].text, "expected '(' to start a fact");
    std::size_t close = k + 1;
    while (close < toks.size() && toks[close].text != ")") ++close;
    if (close >= toks.size()) return err(line_no, toks[k].column, "(", "fact is not closed with ')'");
    std::string written;
    for (std::size_t q = k + 1; q < close; ++q) written += (written.empty() ? "" : " ") + toks[q].text;
    written = "(" + written + ")";
    const std::size_t n = close - k - 1;
    if (n == 0) return err(line_no, toks[k].column, written, "empty fact");
    const Token& rel = toks[k + 1];
    Fact f;
    std::size_t want = 0;
    if (rel.text == "AT") f.rel = Rel::At, want = 2;
    else if (rel.text == "ON") f.rel = Rel::On, want = 2;
    else if (rel.text == "HOLDING") f.rel = Rel::Holding, want = 1;
    else return err(line_no, rel.column, rel.text, "unknown relation (expected AT, ON or HOLDING)");
    if (n - 1 != want)
      return err(line_no, rel.column, written,
                 rel.text + " takes " + std::to_string(want) + " object(s)");
    for (std::size_t q = k + 2; q < close; ++q)
      if (!is_object_name(toks[q].text))
        return err(line_no, toks[q].column, toks[q].text, "bad object name");
    f.a = toks[k + 2].text;
    if (want == 2) f.b = toks[k + 3].text;
    facts.push_back({f, line_no, toks[k].column, written});
    k = close + 1;
  }
  return facts;
}

}  // namespace

std::variant<std::vector<Fact>, ParseError> parse_facts(std::string_view line) {
  auto placed = parse_fact_tokens(tokenize(line), 1, "");
  if (auto* e = std::get_if<ParseError>(&placed)) return *e;
  std::vector<Fact> out;
  for (const auto& pf : std::get<std::vector<PlacedFact>>(placed)) out.push_back(pf.fact);
  return out;
}

std::variant<WorldSpec, ParseError> parse_world(std::string_view text, std::string_view file) {
  WorldSpec spec;
  std::vector<PlacedFact> facts;
  bool saw_places = false;
  const std::string fname{file};
  auto err = [&](int line, int col, std::string token, std::string msg) {
    return ParseError{fname, line, col, std::move(token), std::move(msg)};
  };

  std::istringstream in{std::string(text)};
  std::string raw;
  for (int line_no = 1; std::getline(in, raw); ++line_no) {
    const auto toks = tokenize(raw);
    if (toks.empty()) continue;
    const Token& head = toks[0];
    if (head.text == "places") {
      if (toks.size() < 2) return err(line_no, head.column, head.text, "'places' needs at least one place");
      for (std::size_t k = 1; k < toks.size(); ++k) {
        if (!is_object_name(toks[k].text))
          return err(line_no, toks[k].column, toks[k].text, "bad place name");
        if (std::find(spec.places.begin(), spec.places.end(), toks[k].text) != spec.places.end())
          return err(line_no, toks[k].column, toks[k].text, "place declared twice");
        spec.places.push_back(toks[k].text);
      }
      saw_places = true;
      continue;
    }
    if (head.text == "require") {
      if (toks.size() != 3)
        return err(line_no, head.column, head.text, "expected 'require <primitive> <condition>'");
      if (toks[1].text == "release" && toks[2].text == "grounded") {
        spec.release_grounded = true;
        continue;
      }
      return err(line_no, toks[2].column, toks[1].text + " " + toks[2].text,
                 "unknown requirement (known: 'release grounded')");
    }
    if (head.text != "(")
      return err(line_no, head.column, head.text,
                 "expected 'places', 'require' or a fact like (ON A B)");
    auto line_facts = parse_fact_tokens(toks, line_no, fname);
    if (auto* e = std::get_if<ParseError>(&line_facts)) return *e;
    for (auto& pf : std::get<std::vector<PlacedFact>>(line_facts)) facts.push_back(std::move(pf));
  }
  if (!saw_places) return err(0, 0, "", "no 'places' line");

  auto is_place = [&](const std::string& n) {
    return std::find(spec.places.begin(), spec.places.end(), n) != spec.places.end();
  };
  for (const auto& pf : facts) {
    const Fact& f = pf.fact;
    if (is_place(f.a))
      return err(pf.line, pf.column, pf.token, "'" + f.a + "' is a place, not a block");
    if (f.rel == Rel::At && !is_place(f.b))
      return err(pf.line, pf.column, pf.token, "place '" + f.b + "' is not declared");
    if (f.rel == Rel::On && is_place(f.b))
      return err(pf.line, pf.column, pf.token, "'" + f.b + "' is a place; use (AT " + f.a + " " + f.b + ")");
    if (f.rel == Rel::On && f.a == f.b)
      return err(pf.line, pf.column, pf.token, "a block cannot be on itself");
    if (std::find(spec.blocks.begin(), spec.blocks.end(), f.a) == spec.blocks.end())
      spec.blocks.push_back(f.a);
  }
  // Each block is supported once; each support carries at most one block; one arm.
  for (std::size_t i = 0; i < facts.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      const Fact& f = facts[i].fact;
      const Fact& g = facts[j].fact;
      if (f.a == g.a)
        return err(facts[i].line, facts[i].column, facts[i].token,
                   "block '" + f.a + "' already placed by " + g.to_string() + " on line " +
                       std::to_string(facts[j].line));
      if (f.rel == Rel::Holding && g.rel == Rel::Holding)
        return err(facts[i].line, facts[i].column, facts[i].token, "the arm holds one block only");
      if (f.rel != Rel::Holding && f.b == g.b && g.rel != Rel::Holding)
        return err(facts[i].line, facts[i].column, facts[i].token,
                   "'" + f.b + "' already carries '" + g.a + "'");
    }
  }
  for (const auto& pf : facts) {
    if (pf.fact.rel == Rel::On &&
        std::find(spec.blocks.begin(), spec.blocks.end(), pf.fact.b) == spec.blocks.end())
      return err(pf.line, pf.column, pf.token, "block '" + pf.fact.b + "' has no fact placing it");
  }
  // Every chain of ON must end on a place (no cycles, nothing under a held block).
  for (const auto& pf : facts) {
    std::string cur = pf.fact.a;
    for (std::size_t steps = 0;; ++steps) {
      auto sup = std::find_if(facts.begin(), facts.end(), [&](const PlacedFact& q) { return q.fact.a == cur; });
      if (sup->fact.rel == Rel::At || (sup->fact.rel == Rel::Holding && cur == pf.fact.a)) break;
      if (sup->fact.rel == Rel::Holding)
        return err(pf.line, pf.column, pf.token, "'" + cur + "' is held and cannot carry blocks");
      if (steps > facts.size())
        return err(pf.line, pf.column, pf.token, "blocks stand on each other in a cycle");
      cur = sup->fact.b;
    }
  }
  std::vector<Fact> plain;
  for (const auto& pf : facts) plain.push_back(pf.fact);
  spec.initial = State(std::move(plain));
  return spec;
}

std::variant<WorldSpec, ParseError> load_world(const std::string& path) {
  std::ifstream in(path);
  if (!in) return ParseError{path, 0, 0, path, "cannot read world file"};
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_world(ss.str(), path);
}

BlocksWorld::BlocksWorld(WorldSpec spec) : spec_(std::move(spec)), state_(spec_.initial) {}

bool BlocksWorld::is_place(std::string_view n) const {
  return std::find(spec_.places.begin(), spec_.places.end(), n) != spec_.places.end();
}

bool BlocksWorld::is_block(std::string_view n) const {
  return std::find(spec_.blocks.begin(), spec_.blocks.end(), n) != spec_.blocks.end();
}

bool BlocksWorld::can_release_on(const std::string& held, const std::string& target) const {
  if (target == held) return false;
  if (is_place(target)) return !state_.on_top_of(target);
  if (!is_block(target) || state_.on_top_of(target)) return false;
  const auto sup = state_.support_of(target);
  if (!sup) return false;  // the target is the held block
  return !spec_.release_grounded || sup->rel == Rel::At;
}

bool BlocksWorld::execute(const Primitive& p) {
  const auto held = state_.held();
  if (p.kind == PrimKind::Liftup) {
    if (held || !is_block(p.arg) || state_.on_top_of(p.arg)) return false;
    const auto sup = state_.support_of(p.arg);
    state_.remove(*sup);
    state_.add({Rel::Holding, p.arg, {}});
    return true;
  }
  if (!held) return false;
  std::string target;
  if (!p.anywhere()) {
    if (!can_release_on(*held, p.arg)) return false;
    target = p.arg;
  } else {
    auto allowed = [&](const std::string& n) {
      return std::find(p.excluded.begin(), p.excluded.end(), n) == p.excluded.end() &&
             can_release_on(*held, n);
    };
    for (const auto& pl : spec_.places)
      if (target.empty() && allowed(pl)) target = pl;
    for (const auto& b : spec_.blocks)
      if (target.empty() && allowed(b)) target = b;
    if (target.empty()) return false;
  }
  state_.remove({Rel::Holding, *held, {}});
  state_.add({is_place(target) ? Rel::At : Rel::On, *held, target});
  return true;
}

bool SimulatedExecutor::try_primitive(const Primitive& p) {
  ++tried_;
  return world_.execute(p);
}

}  // namespace rig::learn
