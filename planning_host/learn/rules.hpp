// rules: learned applicability conditions of the primitives, as negated literals, and
// their readable file format (loadable as the planner's rules).
//
// A RuleLiteral belongs to one primitive kind. Its terms are the primitive's argument
// (Param), a constant object, or a variable read "for all" (Forall):
//   liftup(M) requires forall X ~(ON X M)  — liftup(m) needs no block on m.
// A literal whose argument is not yet generalised applies only to that argument
// (arg_const), e.g. liftup(B) requires ~(ON A B).
//
// File format (one literal per line, '#' comments; ?name is a parameter or variable,
// plain names are constants; the parameter is the name inside the primitive's parens):
//   liftup(?M) requires forall ?X ~(ON ?X ?M)
//   release(D) requires ~(ON C D)
// Errors name line, column and token.
#pragma once

#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "planning_host/learn/blocks.hpp"

namespace rig::learn {

enum class TermKind { Param, Const, Forall };

struct Term {
  TermKind kind = TermKind::Const;
  std::string name;  // Const: the object; Forall: the variable's name; Param: unused
  // A variable's name is only a label: any two Forall terms compare equal.
  friend bool operator==(const Term& x, const Term& y) {
    return x.kind == y.kind && (x.kind == TermKind::Forall || x.name == y.name);
  }
};

struct RuleLiteral {
  PrimKind kind = PrimKind::Liftup;
  std::string arg_const;  // "" when the argument is a parameter (holds for every argument)
  Rel rel = Rel::On;
  Term a;
  Term b;  // unused for HOLDING
  friend bool operator==(const RuleLiteral&, const RuleLiteral&) = default;
};

class RuleSet {
 public:
  void add(RuleLiteral lit);  // ignores duplicates
  const std::vector<RuleLiteral>& literals() const { return literals_; }
  bool empty() const { return literals_.empty(); }

  // Facts of s that break a learned literal of kind(arg). O(literals * facts).
  // tentative: read every non-argument constant as "any object" and apply literals to any
  // argument — the guess the learner plans experiments with before it has generalised.
  std::vector<Fact> violations(PrimKind kind, std::string_view arg, const State& s,
                               bool tentative = false) const;
  bool applicable(const Primitive& p, const State& s) const {
    return p.anywhere() || violations(p.kind, p.arg, s).empty();
  }

  // Paper notation for one primitive or a compound, e.g.
  // "puton(M N): ∀X ~(ON X M) ∧ ∀Y ~(ON Y N)"; variables are named X, Y, Z, ... in order.
  std::string describe(const Action& action) const;

  std::string to_text() const;  // the file format above
  static std::variant<RuleSet, ParseError> parse(std::string_view text, std::string_view file);
  static std::variant<RuleSet, ParseError> load(const std::string& path);

 private:
  std::vector<RuleLiteral> literals_;
};

}  // namespace rig::learn
