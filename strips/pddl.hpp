// pddl: a reader and writer for the STRIPS subset of PDDL the learner takes.
//
// Subset: requirements :strips :typing :negative-preconditions :equality;
//   (define (domain N) (:requirements ...) (:types ...) (:constants ...) (:predicates ...)
//           (:action A :parameters (...) :precondition (and ...) :effect (and ...)) ...)
//   (define (problem N) (:domain N) (:objects ...) (:init atoms) (:goal (and literals)))
// A precondition or goal is a conjunction of atoms, (not atom) and (= t1 t2) / (not (= ..));
// an effect is a conjunction of atoms and (not atom). Typed lists `a b - t c` (c is
// `object`). ';' starts a comment. Names are case-insensitive and kept in lower case.
// Anything else is an error that names the feature (":conditional-effects is not
// supported"), and every error names file, line, column and token (ParseError).
//
// Checked: every predicate, type, constant, object and variable is declared; arities and
// argument types agree; a negative literal needs :negative-preconditions, = needs
// :equality, types need :typing. Costs: linear in the text plus the declarations' sizes.
#pragma once

#include <string>
#include <string_view>
#include <variant>
#include <vector>


namespace rig::pddl {

// A parse error names where (1-based line and column) and the offending token.
struct ParseError {
  std::string file;  // "" for strings given on the command line
  int line = 0;
  int column = 0;
  std::string token;
  std::string message;
  std::string to_string() const;  // "file:line:col: message (at 'token')"
};

struct Typed {  // a parameter, constant or object: "?x - block", "a - block"
  std::string name;
  std::string type = "object";
  friend bool operator==(const Typed&, const Typed&) = default;
};

struct Atom {  // (on ?x ?y), (on a b); pred "=" for equality
  std::string pred;
  std::vector<std::string> args;  // variables start with '?'
  friend bool operator==(const Atom&, const Atom&) = default;
  std::string to_string() const;  // "(on ?x b)"
};

struct Literal {
  bool positive = true;
  Atom atom;
  friend bool operator==(const Literal&, const Literal&) = default;
  std::string to_string() const;  // "(not (on ?x b))"
};

struct ActionSchema {
  std::string name;
  std::vector<Typed> params;
  std::vector<Literal> precondition;
  std::vector<Literal> effect;  // written order; negative = delete
  friend bool operator==(const ActionSchema&, const ActionSchema&) = default;
};

struct Predicate {
  std::string name;
  std::vector<Typed> params;
  friend bool operator==(const Predicate&, const Predicate&) = default;
};

struct Domain {
  std::string name;
  std::vector<std::string> requirements;  // ":strips", ...
  std::vector<Typed> types;               // name and parent type
  std::vector<Typed> constants;
  std::vector<Predicate> predicates;
  std::vector<ActionSchema> actions;
  friend bool operator==(const Domain&, const Domain&) = default;

  const Predicate* predicate(std::string_view name) const;
  const ActionSchema* action(std::string_view name) const;
  // t is s or a (transitive) subtype of s; every type is a subtype of "object".
  bool is_subtype(std::string_view t, std::string_view s) const;
  bool has_requirement(std::string_view req) const;  // :strips is implied
  // The same domain with every precondition removed (what the learner is given).
  Domain without_preconditions() const;
};

struct Problem {
  std::string name;
  std::string domain;
  std::vector<Typed> objects;
  std::vector<Atom> init;
  std::vector<Literal> goal;
  friend bool operator==(const Problem&, const Problem&) = default;
};

// `file` only names the source in errors.
std::variant<Domain, ParseError> parse_domain(std::string_view text, std::string_view file);
std::variant<Problem, ParseError> parse_problem(std::string_view text, std::string_view file,
                                                const Domain& domain);
// A goal given on the command line: "(on a b)" or "(and (on a b) (not (clear c)))",
// ground, over the domain's predicates and the problem's objects.
std::variant<std::vector<Literal>, ParseError> parse_goal_literals(std::string_view text,
                                                                   std::string_view file,
                                                                   const Domain& domain,
                                                                   const Problem& problem);
// Reads a file; an unreadable one is a ParseError with line 0.
std::variant<Domain, ParseError> load_domain(const std::string& path);
std::variant<Problem, ParseError> load_problem(const std::string& path, const Domain& domain);

// PDDL text that parse_domain reads back to an equal Domain. `comments` are written as
// ';' lines above the action of the same index (empty: none).
std::string to_pddl(const Domain& d, const std::vector<std::vector<std::string>>& comments = {});
std::string to_pddl(const Problem& p);

}  // namespace rig::pddl
