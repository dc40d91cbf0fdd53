// map_generator: large seeded route maps for tests and benchmarks.
//
// A map is a lattice of route lines every `spacing` cells in x and y (lines at 0,
// spacing, 2*spacing, ... below the size), i.e. blocks x blocks city blocks. Each
// segment between two neighbouring crossings is kept, or with probability `missing` is
// removed; a removed segment keeps a stub of random length (0 .. spacing-2 cells) on one
// end, so routes "end midway" as in PAPER.md §3.1 and dead ends appear.
//
// Deterministic: the same spec gives the same map on every platform (own splitmix64
// generator, no std:: distributions). Cost: O(width*height) time and memory.
#pragma once

#include <cstdint>

#include "route/route_map.hpp"

namespace rig::route {

struct GridMapSpec {
  int blocks = 8;          // city blocks per side; the map is blocks*spacing + 1 cells wide
  int spacing = 6;         // cells between parallel lines (>= 2)
  double missing = 0.15;   // probability that a segment is removed (0..1)
  std::uint64_t seed = 1;
};

// Side of the square map the spec produces, in cells.
constexpr int grid_map_side(const GridMapSpec& s) { return s.blocks * s.spacing + 1; }

// Builds the map. Precondition: blocks >= 1, 2 <= spacing, side <= 16384.
RouteMap generate_grid_map(const GridMapSpec& spec);

// The small deterministic generator the map generator uses; exposed so tests and
// benchmarks draw start/goal cells and blockages reproducibly.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next();
  double uniform01();                        // [0, 1)
  int below(int n);                          // [0, n), n >= 1
 private:
  std::uint64_t state_;
};

}  // namespace rig::route
