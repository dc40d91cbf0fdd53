// generators: a seeded random problem generator per benchmark domain (issue 28.2).
// Deterministic in (domain, size, seed); size 1 is the smallest (a few objects), each step
// adds objects. Every problem generated is solvable in the true domain (by construction;
// the checker confirms it on each run).
//   blocksworld  2+size blocks in random stacks; goal: up to three on-facts of another arrangement
//   gripper      2 rooms (3 from size 3), 1+size balls; goal: each ball in a random other room
//   ferry        2 locations (3 from size 2), 1+size cars; goal: each car elsewhere
//   miconic      1+size floors above one another, size passengers, origin != destination
//   logistics    2 cities (airport + post office each), a truck per city, one airplane,
//                size packages at random locations; goal: random other locations
//   visitall     a 2 x (1+size) grid, the robot on a random cell; goal: every cell visited
//   hanoi        1+size discs on a random peg of three; goal: all on another peg
//   childsnack   1+size children at 1-2 tables, some allergic; as many breads and contents
//                (enough gluten-free ones), sandwiches and one tray
//   sokoban      a corridor of 4+size cells, one box, the robot on one side; goal: the box
//                pushed further along from that side
#pragma once

#include <string>
#include <vector>

#include "strips/pddl.hpp"

namespace rig::learn::bench {

const std::vector<std::string>& bench_domains();
pddl::Problem generate(const std::string& domain, int size, unsigned seed);

}  // namespace rig::learn::bench
