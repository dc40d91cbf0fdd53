// blocks_domain: the blocks world as a second domain of the PSS core
// (planning_host/pss/pss.hpp), with the learned RuleSet as the rules' applicability
// conditions — how the planner uses what the learner found (PAPER.md §3.2 result).
//
// One PSS rule per concrete primitive: liftup(X) for every block, release(Y) for every
// block and place. A rule applies when the learner's effect model allows it (one block
// in the arm: liftup with an empty arm, release with a full one, not onto itself) and the
// learned rules hold; its effect moves the block on the model. Every primitive ends at a
// decision point, so SIM is the identity. The criterion counts goal facts still false,
// then the blocks stacked above the objects of those facts.
//
// Cost: per PSS expansion O(objects x (rules x facts)); states are keyed by a hash of
// their sorted facts.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "planning_host/learn/blocks.hpp"
#include "planning_host/learn/rules.hpp"
#include "planning_host/pss/pss.hpp"

namespace rig::learn {

struct BlocksDomain {
  using State = learn::State;
  using Action = Primitive;
  using Goal = std::vector<Fact>;  // all must hold
  using Instruction = std::monostate;
  struct Model {
    RuleSet rules;  // learned or loaded applicability conditions
    std::vector<std::string> blocks;
    std::vector<std::string> places;
  };
  static bool contains(const State& s, const Goal& g);
  // Goal includes goal: the PSS core compares goals with contains(goal, goal) in start().
  static bool contains(const Goal& a, const Goal& b);
  static std::optional<State> simulate(const Model&, const State&, const State& possibility,
                                       const Action&) {
    return possibility;
  }
  static std::uint64_t key(const State& s);
};

pss::RuleBook<BlocksDomain> blocks_rule_book(const BlocksDomain::Model& model);
pss::Criterion<BlocksDomain> blocks_goal_distance();

struct BlocksPlan {
  bool found = false;
  std::vector<Primitive> steps;  // oldest first
  int pss_steps = 0;             // Pss::step calls used
};

// Runs the PSS loop on the model from `start` until the goal or `max_pss_steps`.
BlocksPlan plan_blocks(const BlocksDomain::Model& model, const State& start,
                       const BlocksDomain::Goal& goal, int max_pss_steps = 2000);

}  // namespace rig::learn
