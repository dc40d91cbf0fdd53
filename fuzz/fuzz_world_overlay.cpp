// fuzz_world_overlay: the firmware simulator's truth overlay / control-command grammar
// (firmware_sim/world.cpp) on arbitrary text, applied to a small world, then painted.
// Oracle: a failed overlay names "name:line: message"; painting any accepted world stays
// inside the floor image (ASan); `status` always answers.
#include <string>

#include "firmware_sim/world.hpp"
#include "fuzz/fuzz_input.hpp"

using namespace rig;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const route::RouteMap map = [] {
    auto m = route::RouteMap::parse("#####\n#.#.#\n#####\n#...#\n#####\n", "small.map");
    return std::get<route::RouteMap>(m);
  }();
  sim::WorldLook look;
  look.px_per_m = 20.0;  // a small floor: painting stays cheap
  sim::World world(map, look);
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const sim::CommandResult r = world.apply_overlay(text, "fuzz.overlay");
  if (!r.ok) RIG_FUZZ_CHECK(r.message.rfind("fuzz.overlay:", 0) == 0);
  RIG_FUZZ_CHECK(world.apply("status").ok);
  (void)world.floor();
  return 0;
}
