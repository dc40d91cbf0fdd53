// blocks: the blocks world of PAPER.md §3.2 — facts, states, primitives, goals.
//
// Objects are names: blocks (A, B, ...) and places (1, 2, ...). Facts:
//   (AT X P)     block X stands on place P
//   (ON X Y)     block X stands on block Y
//   (HOLDING X)  the arm holds X (the arm is an implicit argument of every liftup)
// Primitives: liftup(X); release(Y) puts what is held on block or place Y;
// release(~P ~Q) puts it anywhere but on P or Q (the paper's release(~P), with the
// exclusion widened to every object an experiment must keep free).
// Compound actions: puton(M N) = liftup(M) then release(N).
//
// Plain value types; a State keeps its facts in insertion order so that hypotheses come
// out in the order the paper lists them. All queries are O(facts).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "strips/pddl.hpp"  // ParseError

namespace rig::learn {

enum class Rel { At, On, Holding };
std::string_view rel_name(Rel r);  // "AT", "ON", "HOLDING"

struct Fact {
  Rel rel = Rel::At;
  std::string a;  // the block
  std::string b;  // place (AT), block below (ON); empty for HOLDING
  friend bool operator==(const Fact&, const Fact&) = default;
  bool mentions(std::string_view name) const { return a == name || b == name; }
  std::string to_string() const;  // "(ON A B)"
};

class State {
 public:
  State() = default;
  explicit State(std::vector<Fact> facts) : facts_(std::move(facts)) {}

  const std::vector<Fact>& facts() const { return facts_; }
  bool has(const Fact& f) const;
  void add(const Fact& f);     // no-op when present; appends otherwise
  void remove(const Fact& f);  // no-op when absent

  std::optional<std::string> held() const;
  std::optional<Fact> support_of(std::string_view block) const;  // its AT or ON fact
  std::optional<std::string> on_top_of(std::string_view object) const;  // ON z object / AT z place
  std::vector<Fact> mentioning(std::string_view name) const;
  std::vector<std::string> blocks() const;  // every block in a fact, first-appearance order
  bool is_place(std::string_view name) const;  // appears as the place of an AT fact

  std::string to_string() const;  // "(AT B 1) (ON A B)"
  friend bool operator==(const State&, const State&) = default;

 private:
  std::vector<Fact> facts_;
};

enum class PrimKind { Liftup, Release };
std::string_view prim_name(PrimKind k);  // "liftup", "release"

struct Primitive {
  PrimKind kind = PrimKind::Liftup;
  std::string arg;                    // X of liftup(X), Y of release(Y); empty for release(~...)
  std::vector<std::string> excluded;  // release(~P ~Q): the objects it must not go on
  bool anywhere() const { return kind == PrimKind::Release && arg.empty(); }
  friend bool operator==(const Primitive&, const Primitive&) = default;
  std::string to_string() const;  // "liftup(A)", "release(D)", "release(~B ~C)"

  static Primitive liftup(std::string x) { return {PrimKind::Liftup, std::move(x), {}}; }
  static Primitive release(std::string y) { return {PrimKind::Release, std::move(y), {}}; }
  static Primitive release_except(std::vector<std::string> ex) {
    return {PrimKind::Release, {}, std::move(ex)};
  }
};

// One step of a goal: a primitive or a compound (only puton(M N) is defined).
struct Action {
  std::string name;               // "liftup", "release", "puton"
  std::vector<std::string> args;
  std::vector<Primitive> expansion() const;  // puton(M N) -> liftup(M), release(N)
  std::vector<std::string> params() const;   // formal names: puton -> M N; liftup -> M; release -> N
  std::string to_string() const;             // "puton(B D)"
};

// Parse errors are the PDDL reader's (strips/pddl.hpp): file, line, column, token.
using ParseError = pddl::ParseError;

// Goal text: actions separated by blanks or ';', e.g. "puton(B D)" or
// "liftup(A) liftup(C)". Arguments are separated by blanks or ','.
std::variant<std::vector<Action>, ParseError> parse_goal(std::string_view text);

// The inverse of Primitive::to_string: "liftup(A)", "release(D)", "release(~B ~C)".
std::variant<Primitive, ParseError> parse_primitive(std::string_view text);

// Names: a letter or digit followed by letters, digits, '_' or '-'.
bool is_object_name(std::string_view s);

}  // namespace rig::learn
