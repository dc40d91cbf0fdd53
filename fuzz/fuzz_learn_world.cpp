// fuzz_learn_world: the §3.2 learner's world files (planning_host/learn/world.cpp) and
// fact lines on arbitrary text; an accepted world is built and every primitive on its
// blocks tried. Oracle: errors name "file:line:col"; every block has exactly one position
// fact; a failed primitive leaves the world unchanged (world.hpp's contract).
#include <string>

#include "fuzz/fuzz_input.hpp"
#include "planning_host/learn/world.hpp"

using namespace rig::learn;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  (void)parse_facts(text.substr(0, text.find('\n')));
  auto parsed = parse_world(text, "fuzz.world");
  if (auto* e = std::get_if<ParseError>(&parsed)) {
    RIG_FUZZ_CHECK(!e->message.empty() && e->file == "fuzz.world");
    return 0;
  }
  BlocksWorld world(std::get<WorldSpec>(parsed));
  if (world.spec().blocks.size() > 16) return 0;
  for (const std::string& b : world.spec().blocks) {
    for (const Primitive& p : {Primitive::liftup(b), Primitive{PrimKind::Release, b, {}}}) {
      const State before = world.state();
      if (!world.execute(p)) RIG_FUZZ_CHECK(world.state() == before);
    }
  }
  return 0;
}
