#include "strips/pddl.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

namespace rig::pddl {

std::string ParseError::to_string() const {
  std::string s;
  if (!file.empty()) s += file + ":";
  s += std::to_string(line) + ":" + std::to_string(column) + ": " + message;
  if (!token.empty()) s += " (at '" + token + "')";
  return s;
}


namespace {

// ---- s-expressions with positions ------------------------------------------------

struct Node {
  bool list = false;
  std::string sym;  // lower case; for a list: "("
  int line = 0, column = 0;
  std::vector<Node> kids;
};

struct Failure {  // thrown inside the reader, returned as ParseError
  ParseError error;
};

[[noreturn]] void fail_at(const Node& n, std::string_view file, const std::string& message) {
  throw Failure{{std::string(file), n.line, n.column, n.list ? "(" : n.sym, message}};
}

class Reader {
 public:
  Reader(std::string_view text, std::string_view file) : text_(text), file_(file) {}

  // Every top-level expression; at least one.
  std::vector<Node> read_all() {
    std::vector<Node> out;
    skip_space();
    while (pos_ < text_.size()) {
      out.push_back(read());
      skip_space();
    }
    return out;
  }

 private:
  static constexpr int kMaxDepth = 64;  // deeper nesting is never STRIPS; bounds recursion

  [[noreturn]] void fail_here(const std::string& token, const std::string& message) {
    throw Failure{{std::string(file_), line_, column_, token, message}};
  }
  void advance() {
    if (text_[pos_] == '\n') {
      ++line_;
      column_ = 1;
    } else {
      ++column_;
    }
    ++pos_;
  }
  void skip_space() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == ';') {
        while (pos_ < text_.size() && text_[pos_] != '\n') advance();
      } else if (std::isspace(static_cast<unsigned char>(c))) {
        advance();
      } else {
        return;
      }
    }
  }
  Node read() {
    Node n;
    n.line = line_;
    n.column = column_;
    const char c = text_[pos_];
    if (c == ')') fail_here(")", "unexpected ')'");
    if (c != '(') {
      while (pos_ < text_.size()) {
        const char d = text_[pos_];
        if (d == '(' || d == ')' || d == ';' || std::isspace(static_cast<unsigned char>(d))) break;
        n.sym += static_cast<char>(std::tolower(static_cast<unsigned char>(d)));
        advance();
      }
      return n;
    }
    if (++depth_ > kMaxDepth) fail_here("(", "nesting deeper than 64 levels");
    n.list = true;
    n.sym = "(";
    advance();
    for (;;) {
      skip_space();
      if (pos_ >= text_.size()) {
        throw Failure{{std::string(file_), n.line, n.column, "(", "this '(' is never closed"}};
      }
      if (text_[pos_] == ')') {
        advance();
        --depth_;
        return n;
      }
      n.kids.push_back(read());
    }
  }

  std::string_view text_;
  std::string_view file_;
  std::size_t pos_ = 0;
  int line_ = 1, column_ = 1, depth_ = 0;
};

// A letter first, as PDDL wants; a digit is accepted too (the paper's places 1 2 3).
bool is_name(std::string_view s) {
  if (s.empty() || !std::isalnum(static_cast<unsigned char>(s[0]))) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_';
  });
}
bool is_var(std::string_view s) { return s.size() > 1 && s[0] == '?' && is_name(s.substr(1)); }

const std::vector<std::string> kSupported = {":strips", ":typing", ":negative-preconditions", ":equality"};

// Features outside the subset, by the keyword that introduces them.
std::optional<std::string> feature_of(std::string_view word) {
  static const std::map<std::string, std::string, std::less<>> kFeatures = {
      {"or", ":disjunctive-preconditions"},   {"imply", ":disjunctive-preconditions"},
      {"exists", ":existential-preconditions"}, {"forall", ":universal-preconditions"},
      {"when", ":conditional-effects"},        {"increase", ":numeric-fluents"},
      {"decrease", ":numeric-fluents"},        {"assign", ":numeric-fluents"},
      {"either", "'either' types"},            {":functions", ":numeric-fluents"},
      {":derived", ":derived-predicates"},     {":durative-action", ":durative-actions"},
      {":constraints", ":constraints"},        {":metric", ":action-costs"},
      {":timed-initial-literals", ":timed-initial-literals"}};
  const auto it = kFeatures.find(word);
  if (it == kFeatures.end()) return std::nullopt;
  return it->second;
}

const std::string kSubsetNote = " (the reader takes :strips :typing :negative-preconditions :equality)";

class Interpreter {
 public:
  explicit Interpreter(std::string_view file) : file_(file) {}

  [[noreturn]] void fail(const Node& n, const std::string& message) const { fail_at(n, file_, message); }

  const Node& single_define(const std::vector<Node>& top, const std::string& what) const {
    if (top.empty()) throw Failure{{std::string(file_), 1, 1, "", "empty file: expected (define (" + what + " ...) ...)"}};
    if (top.size() > 1) fail(top[1], "text after the (define ...) expression");
    const Node& d = top[0];
    if (!d.list || d.kids.empty() || d.kids[0].list || d.kids[0].sym != "define")
      fail(d, "expected (define (" + what + " NAME) ...)");
    if (d.kids.size() < 2 || !d.kids[1].list || d.kids[1].kids.size() != 2 || d.kids[1].kids[0].sym != what ||
        !is_name(d.kids[1].kids[1].sym))
      fail(d.kids.size() < 2 ? d : d.kids[1], "expected (" + what + " NAME)");
    return d;
  }

  static const std::string& keyword(const Node& section) {
    static const std::string none;
    return section.list && !section.kids.empty() && !section.kids[0].list ? section.kids[0].sym : none;
  }

  void reject_unsupported(const Node& n) const {
    if (const auto f = feature_of(n.sym)) fail(n, *f + " is not supported" + kSubsetNote);
  }

  // `a b - t c`: names (variables when vars) with their types.
  std::vector<Typed> typed_list(const Node& list, std::size_t from, bool vars, const Domain* d) const {
    std::vector<Typed> out;
    std::size_t pending = 0;
    for (std::size_t i = from; i < list.kids.size(); ++i) {
      const Node& k = list.kids[i];
      if (k.list) {
        if (!k.kids.empty()) reject_unsupported(k.kids[0]);
        fail(k, "expected a name or '-'");
      }
      if (k.sym == "-") {
        if (i + 1 >= list.kids.size()) fail(k, "'-' without a type");
        const Node& t = list.kids[++i];
        if (t.list && !t.kids.empty()) reject_unsupported(t.kids[0]);
        if (t.list || !is_name(t.sym)) fail(t, "expected a type name");
        if (d && !d->has_requirement(":typing")) fail(k, "types need :typing in :requirements");
        if (d && !declared_type(*d, t.sym)) fail(t, "type '" + t.sym + "' is not declared");
        if (pending == 0) fail(k, "'-' without names before it");
        for (std::size_t j = out.size() - pending; j < out.size(); ++j) out[j].type = t.sym;
        pending = 0;
        continue;
      }
      if (vars ? !is_var(k.sym) : !is_name(k.sym))
        fail(k, vars ? "expected a variable (?name)" : "expected a name");
      for (const auto& o : out)
        if (o.name == k.sym) fail(k, "'" + k.sym + "' is declared twice");
      out.push_back({k.sym, "object"});
      ++pending;
    }
    return out;
  }

  static bool declared_type(const Domain& d, std::string_view t) {
    return t == "object" || std::any_of(d.types.begin(), d.types.end(), [&](const Typed& x) { return x.name == t; });
  }

  void requirements(const Node& s, Domain& d) const {
    for (std::size_t i = 1; i < s.kids.size(); ++i) {
      const Node& r = s.kids[i];
      if (r.list) fail(r, "expected a requirement like :strips");
      if (std::find(kSupported.begin(), kSupported.end(), r.sym) == kSupported.end())
        fail(r, r.sym + " is not supported" + kSubsetNote);
      d.requirements.push_back(r.sym);
    }
  }

  void types(const Node& s, Domain& d) const {
    if (!d.has_requirement(":typing")) fail(s, ":types needs :typing in :requirements");
    // Parents may be declared later in the same list or be "object".
    d.types = typed_list(s, 1, false, nullptr);
    for (std::size_t i = 0; i < d.types.size(); ++i)  // a parent not listed is a subtype of object
      if (!declared_type(d, d.types[i].type)) d.types.push_back({d.types[i].type, "object"});
    for (const auto& t : d.types)
      if (t.name == "object") fail(s, "'object' is built in and cannot be declared");
    for (const auto& t : d.types) {  // no cycles: walk up at most |types| steps
      std::string cur = t.type;
      for (std::size_t n = 0; cur != "object"; ++n) {
        if (n > d.types.size() || cur == t.name) fail(s, "type '" + t.name + "' is its own ancestor");
        const auto it = std::find_if(d.types.begin(), d.types.end(), [&](const Typed& x) { return x.name == cur; });
        cur = it->type;
      }
    }
  }

  void predicates(const Node& s, Domain& d) const {
    for (std::size_t i = 1; i < s.kids.size(); ++i) {
      const Node& p = s.kids[i];
      if (!p.list || p.kids.empty() || p.kids[0].list || !is_name(p.kids[0].sym))
        fail(p, "expected (predicate ?arg ...)");
      if (d.predicate(p.kids[0].sym)) fail(p.kids[0], "predicate '" + p.kids[0].sym + "' is declared twice");
      d.predicates.push_back({p.kids[0].sym, typed_list(p, 1, true, &d)});
    }
  }

  // A term inside an action (a parameter or a constant) or a problem (an object); its type.
  std::string term_type(const Node& t, const Domain& d, const std::vector<Typed>& scope, bool ground) const {
    if (t.list) fail(t, "expected a variable or a name");
    if (is_var(t.sym)) {
      if (ground) fail(t, "a variable in a ground formula");
      for (const auto& v : scope)
        if (v.name == t.sym) return v.type;
      fail(t, "variable '" + t.sym + "' is not a parameter of this action");
    }
    for (const auto& c : d.constants)
      if (c.name == t.sym) return c.type;
    if (ground)
      for (const auto& o : scope)
        if (o.name == t.sym) return o.type;
    fail(t, std::string(ground ? "object" : "constant") + " '" + t.sym + "' is not declared");
  }

  Atom atom(const Node& n, const Domain& d, const std::vector<Typed>& scope, bool ground) const {
    if (!n.list || n.kids.empty() || n.kids[0].list) fail(n, "expected an atom (predicate args...)");
    reject_unsupported(n.kids[0]);
    Atom a{n.kids[0].sym, {}};
    std::vector<std::string> types;
    for (std::size_t i = 1; i < n.kids.size(); ++i) {
      types.push_back(term_type(n.kids[i], d, scope, ground));
      a.args.push_back(n.kids[i].sym);
    }
    if (a.pred == "=") {
      if (!d.has_requirement(":equality")) fail(n.kids[0], "'=' needs :equality in :requirements");
      if (a.args.size() != 2) fail(n, "'=' takes two terms");
      return a;
    }
    const Predicate* p = d.predicate(a.pred);
    if (!p) fail(n.kids[0], "predicate '" + a.pred + "' is not declared");
    if (p->params.size() != a.args.size())
      fail(n, "'" + a.pred + "' takes " + std::to_string(p->params.size()) + " arguments, not " +
                  std::to_string(a.args.size()));
    for (std::size_t i = 0; i < types.size(); ++i)
      if (!d.is_subtype(types[i], p->params[i].type))
        fail(n.kids[i + 1], "'" + a.args[i] + "' is a " + types[i] + ", '" + a.pred + "' wants a " +
                                p->params[i].type + " here");
    return a;
  }

  Literal literal(const Node& n, const Domain& d, const std::vector<Typed>& scope, bool ground, bool effect) const {
    if (n.list && !n.kids.empty() && !n.kids[0].list && n.kids[0].sym == "not") {
      if (n.kids.size() != 2) fail(n, "'not' takes one atom");
      if (!effect && !d.has_requirement(":negative-preconditions") && !is_equality(n.kids[1]))
        fail(n.kids[0], "'not' in a precondition or goal needs :negative-preconditions in :requirements");
      Literal l{false, atom(n.kids[1], d, scope, ground)};
      if (effect && l.atom.pred == "=") fail(n.kids[1], "'=' cannot be an effect");
      return l;
    }
    Literal l{true, atom(n, d, scope, ground)};
    if (effect && l.atom.pred == "=") fail(n, "'=' cannot be an effect");
    return l;
  }

  static bool is_equality(const Node& n) { return n.list && !n.kids.empty() && !n.kids[0].list && n.kids[0].sym == "="; }

  // (and l1 l2 ...), a single literal, or () for none.
  std::vector<Literal> conjunction(const Node& n, const Domain& d, const std::vector<Typed>& scope, bool ground,
                                   bool effect) const {
    if (!n.list) fail(n, "expected a formula in parentheses");
    if (n.kids.empty()) return {};
    if (n.kids[0].list) fail(n.kids[0], "expected 'and' or a predicate");
    std::vector<Literal> out;
    if (n.kids[0].sym == "and") {
      for (std::size_t i = 1; i < n.kids.size(); ++i) {
        if (n.kids[i].list && !n.kids[i].kids.empty() && n.kids[i].kids[0].sym == "and")
          fail(n.kids[i].kids[0], "nested 'and'");
        out.push_back(literal(n.kids[i], d, scope, ground, effect));
      }
    } else {
      out.push_back(literal(n, d, scope, ground, effect));
    }
    return out;
  }

  void action(const Node& s, Domain& d) const {
    if (s.kids.size() < 2 || s.kids[1].list || !is_name(s.kids[1].sym)) fail(s, "expected (:action NAME ...)");
    ActionSchema a;
    a.name = s.kids[1].sym;
    if (d.action(a.name)) fail(s.kids[1], "action '" + a.name + "' is declared twice");
    bool seen_params = false, seen_pre = false, seen_eff = false;
    for (std::size_t i = 2; i < s.kids.size(); i += 2) {
      const Node& key = s.kids[i];
      if (key.list) fail(key, "expected :parameters, :precondition or :effect");
      reject_unsupported(key);
      if (i + 1 >= s.kids.size()) fail(key, key.sym + " without a value");
      const Node& v = s.kids[i + 1];
      if (key.sym == ":parameters" && !seen_params) {
        if (!v.list) fail(v, "expected (?x - type ...)");
        a.params = typed_list(v, 0, true, &d);
        seen_params = true;
      } else if (key.sym == ":precondition" && !seen_pre) {
        a.precondition = conjunction(v, d, a.params, false, false);
        seen_pre = true;
      } else if (key.sym == ":effect" && !seen_eff) {
        a.effect = conjunction(v, d, a.params, false, true);
        seen_eff = true;
      } else {
        fail(key, "unexpected '" + key.sym + "' here (or given twice)");
      }
    }
    d.actions.push_back(std::move(a));
  }

  Domain domain(const std::vector<Node>& top) const {
    const Node& def = single_define(top, "domain");
    Domain d;
    d.name = def.kids[1].kids[1].sym;
    int last_order = -1;
    for (std::size_t i = 2; i < def.kids.size(); ++i) {
      const Node& s = def.kids[i];
      const std::string& k = keyword(s);
      if (k.empty()) fail(s, "expected a section like (:predicates ...)");
      reject_unsupported(s.kids[0]);
      static const std::vector<std::string> kOrder = {":requirements", ":types", ":constants", ":predicates"};
      const auto it = std::find(kOrder.begin(), kOrder.end(), k);
      if (it != kOrder.end()) {
        const int order = static_cast<int>(it - kOrder.begin());
        if (order <= last_order) fail(s.kids[0], k + " given twice or after a later section");
        last_order = order;
      }
      if (k == ":requirements") {
        requirements(s, d);
      } else if (k == ":types") {
        types(s, d);
      } else if (k == ":constants") {
        d.constants = typed_list(s, 1, false, &d);
      } else if (k == ":predicates") {
        predicates(s, d);
      } else if (k == ":action") {
        last_order = 4;
        action(s, d);
      } else {
        fail(s.kids[0], "unknown section '" + k + "'");
      }
    }
    return d;
  }

  Problem problem(const std::vector<Node>& top, const Domain& d) const {
    const Node& def = single_define(top, "problem");
    Problem p;
    p.name = def.kids[1].kids[1].sym;
    bool has_goal = false;
    for (std::size_t i = 2; i < def.kids.size(); ++i) {
      const Node& s = def.kids[i];
      const std::string& k = keyword(s);
      if (k.empty()) fail(s, "expected a section like (:init ...)");
      reject_unsupported(s.kids[0]);
      if (k == ":domain") {
        if (s.kids.size() != 2 || s.kids[1].list) fail(s, "expected (:domain NAME)");
        if (s.kids[1].sym != d.name) fail(s.kids[1], "problem is for domain '" + s.kids[1].sym + "', not '" + d.name + "'");
        p.domain = s.kids[1].sym;
      } else if (k == ":objects") {
        p.objects = typed_list(s, 1, false, &d);
        for (std::size_t j = 0; j < p.objects.size(); ++j)
          for (const auto& c : d.constants)
            if (c.name == p.objects[j].name) fail(s, "object '" + c.name + "' is already a constant of the domain");
      } else if (k == ":init") {
        for (std::size_t j = 1; j < s.kids.size(); ++j) {
          if (s.kids[j].list && !s.kids[j].kids.empty() && s.kids[j].kids[0].sym == "not")
            fail(s.kids[j].kids[0], "(:init ...) lists the true atoms only (closed world)");
          Atom a = atom(s.kids[j], d, p.objects, true);
          if (a.pred == "=") fail(s.kids[j], "'=' cannot be in (:init ...)");
          if (std::find(p.init.begin(), p.init.end(), a) == p.init.end()) p.init.push_back(std::move(a));
        }
      } else if (k == ":goal") {
        if (s.kids.size() != 2) fail(s, "expected (:goal FORMULA)");
        p.goal = conjunction(s.kids[1], d, p.objects, true, false);
        has_goal = true;
      } else {
        fail(s.kids[0], "unknown section '" + k + "'");
      }
    }
    if (p.domain.empty()) fail(def, "the problem has no (:domain NAME)");
    if (!has_goal) fail(def, "the problem has no (:goal ...)");
    return p;
  }

  std::vector<Literal> goal(const std::vector<Node>& top, const Domain& d, const Problem& p) const {
    if (top.size() != 1) {
      if (top.empty()) throw Failure{{std::string(file_), 1, 1, "", "empty goal"}};
      fail(top[1], "text after the goal formula");
    }
    return conjunction(top[0], d, p.objects, true, false);
  }

 private:
  std::string_view file_;
};

template <class T, class F>
std::variant<T, ParseError> guarded(F&& f) {
  try {
    return f();
  } catch (const Failure& e) {
    return e.error;
  }
}

std::variant<std::string, ParseError> slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return ParseError{path, 0, 0, "", "cannot read the file"};
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string typed_text(const std::vector<Typed>& xs, bool typing) {
  std::string out;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    out += (i ? " " : "") + xs[i].name;
    const bool last_of_type = i + 1 == xs.size() || xs[i + 1].type != xs[i].type;
    if (typing && last_of_type) out += " - " + xs[i].type;
  }
  return out;
}

std::string conjunction_text(const std::vector<Literal>& ls) {
  if (ls.empty()) return "()";
  if (ls.size() == 1) return ls[0].to_string();
  std::string out = "(and";
  for (const auto& l : ls) out += " " + l.to_string();
  return out + ")";
}

}  // namespace

std::string Atom::to_string() const {
  std::string out = "(" + pred;
  for (const auto& a : args) out += " " + a;
  return out + ")";
}

std::string Literal::to_string() const { return positive ? atom.to_string() : "(not " + atom.to_string() + ")"; }

const Predicate* Domain::predicate(std::string_view n) const {
  for (const auto& p : predicates)
    if (p.name == n) return &p;
  return nullptr;
}

const ActionSchema* Domain::action(std::string_view n) const {
  for (const auto& a : actions)
    if (a.name == n) return &a;
  return nullptr;
}

bool Domain::is_subtype(std::string_view t, std::string_view s) const {
  std::string cur(t);
  for (std::size_t n = 0; n <= types.size() + 1; ++n) {
    if (cur == s || s == "object") return true;
    const auto it = std::find_if(types.begin(), types.end(), [&](const Typed& x) { return x.name == cur; });
    if (it == types.end()) return false;
    cur = it->type;
  }
  return false;
}

bool Domain::has_requirement(std::string_view req) const {
  return req == ":strips" || std::find(requirements.begin(), requirements.end(), req) != requirements.end();
}

Domain Domain::without_preconditions() const {
  Domain d = *this;
  for (auto& a : d.actions) a.precondition.clear();
  return d;
}

std::variant<Domain, ParseError> parse_domain(std::string_view text, std::string_view file) {
  return guarded<Domain>([&] { return Interpreter(file).domain(Reader(text, file).read_all()); });
}

std::variant<Problem, ParseError> parse_problem(std::string_view text, std::string_view file, const Domain& domain) {
  return guarded<Problem>([&] { return Interpreter(file).problem(Reader(text, file).read_all(), domain); });
}

std::variant<std::vector<Literal>, ParseError> parse_goal_literals(std::string_view text, std::string_view file,
                                                                   const Domain& domain, const Problem& problem) {
  return guarded<std::vector<Literal>>(
      [&] { return Interpreter(file).goal(Reader(text, file).read_all(), domain, problem); });
}

std::variant<Domain, ParseError> load_domain(const std::string& path) {
  auto text = slurp(path);
  if (auto* e = std::get_if<ParseError>(&text)) return *e;
  return parse_domain(std::get<std::string>(text), path);
}

std::variant<Problem, ParseError> load_problem(const std::string& path, const Domain& domain) {
  auto text = slurp(path);
  if (auto* e = std::get_if<ParseError>(&text)) return *e;
  return parse_problem(std::get<std::string>(text), path, domain);
}

std::string to_pddl(const Domain& d, const std::vector<std::vector<std::string>>& comments) {
  const bool typing = d.has_requirement(":typing");
  std::string out = "(define (domain " + d.name + ")\n";
  if (!d.requirements.empty()) {
    out += "  (:requirements";
    for (const auto& r : d.requirements) out += " " + r;
    out += ")\n";
  }
  if (!d.types.empty()) out += "  (:types " + typed_text(d.types, true) + ")\n";
  if (!d.constants.empty()) out += "  (:constants " + typed_text(d.constants, typing) + ")\n";
  out += "  (:predicates";
  for (const auto& p : d.predicates) {
    out += "\n    (" + p.name;
    if (!p.params.empty()) out += " " + typed_text(p.params, typing);
    out += ")";
  }
  out += ")\n";
  for (std::size_t i = 0; i < d.actions.size(); ++i) {
    const auto& a = d.actions[i];
    if (i < comments.size())
      for (const auto& c : comments[i]) out += "  ; " + c + "\n";
    out += "  (:action " + a.name + "\n    :parameters (" + typed_text(a.params, typing) + ")\n";
    if (!a.precondition.empty()) out += "    :precondition " + conjunction_text(a.precondition) + "\n";
    out += "    :effect " + conjunction_text(a.effect) + ")\n";
  }
  return out + ")\n";
}

std::string to_pddl(const Problem& p) {
  std::string out = "(define (problem " + p.name + ") (:domain " + p.domain + ")\n";
  bool typing = std::any_of(p.objects.begin(), p.objects.end(), [](const Typed& t) { return t.type != "object"; });
  out += "  (:objects " + typed_text(p.objects, typing) + ")\n  (:init";
  for (const auto& a : p.init) out += " " + a.to_string();
  return out + ")\n  (:goal " + conjunction_text(p.goal) + "))\n";
}

}  // namespace rig::pddl
