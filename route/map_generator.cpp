#include "route/map_generator.hpp"

namespace rig::route {

std::uint64_t SplitMix64::next() {
  std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

double SplitMix64::uniform01() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }

int SplitMix64::below(int n) { return static_cast<int>(next() % static_cast<std::uint64_t>(n)); }

RouteMap generate_grid_map(const GridMapSpec& spec) {
  const int side = grid_map_side(spec);
  RouteMap map(side, side);
  SplitMix64 rng(spec.seed);
  const int sp = spec.spacing;
  // Crossings stay route cells whatever happens to their segments.
  for (int by = 0; by <= spec.blocks; ++by)
    for (int bx = 0; bx <= spec.blocks; ++bx) map.set_route({bx * sp, by * sp}, true);
  // One segment from crossing (bx,by) towards +x or +y; interior cells 1..sp-1.
  auto lay = [&](Cell from, Dir d) {
    int keep_from = 1, keep_to = sp - 1;  // interior cells kept, inclusive
    if (rng.uniform01() < spec.missing) {
      const int stub = rng.below(sp - 1);  // 0 .. sp-2 cells stay
      if (rng.below(2) == 0) keep_to = stub;            // stub on the `from` end
      else keep_from = sp - stub;                       // stub on the far end
    }
    for (int i = keep_from; i <= keep_to; ++i)
      map.set_route({from.x + dx(d) * i, from.y + dy(d) * i}, true);
  };
  for (int by = 0; by <= spec.blocks; ++by)
    for (int bx = 0; bx <= spec.blocks; ++bx) {
      const Cell c{bx * sp, by * sp};
      if (bx < spec.blocks) lay(c, Dir::E);
      if (by < spec.blocks) lay(c, Dir::S);
    }
  return map;
}

}  // namespace rig::route
