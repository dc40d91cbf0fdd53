// bench_worlds: the family of worlds the tests and the benchmark learn the puton rule on.
//
// blocks >= 4: the paper's Fig. 4 — (AT B 1) (ON A B) (AT D 2) (ON C D) — with every
//              further block (E, F, ...) on a place of its own, two places left free;
//              goal puton(B D).
// blocks == 3: (AT B 1) (ON A B) (AT C 2), goal "puton(B C) puton(A C)" — the only way
//              three blocks make both liftup and release fail once.
// Layout::Tall (blocks >= 4): the further blocks are stacked alternately on A and on C,
//              so the stacks on B and D grow and experiments nest.
#pragma once

#include <string>
#include <vector>

#include "planning_host/learn/blocks.hpp"
#include "planning_host/learn/world.hpp"

namespace rig::learn {

struct BenchWorld {
  std::string text;  // world file text
  WorldSpec spec;
  std::string goal_text;
  std::vector<Action> goal;
};

enum class Layout { Flat, Tall };

// blocks in [3, 26]; throws std::invalid_argument outside.
BenchWorld make_bench_world(int blocks, Layout layout = Layout::Flat);

// True when `rules` is exactly the paper's general rule for puton(M N):
// liftup(M) requires ∀X ~(ON X M), release(N) requires ∀Y ~(ON Y N), nothing else.
bool is_general_puton_rule(const class RuleSet& rules);

}  // namespace rig::learn
