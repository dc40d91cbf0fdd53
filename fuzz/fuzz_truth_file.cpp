// fuzz_truth_file: the robot's truth file as the operator console reads it
// (planning_host/console/truth_tail.hpp: the true pose, then the real world's edits). The
// file crosses from another process, so it is read as untrusted text. Oracles: the edits
// never exceed kMaxWorldEdits; every world line after the revision line is either an edit
// or counted as dropped; and an offer printed back in the publisher's format (the pose line,
// `world REVISION`, one `world KIND X Y [SIDE]` per edit) parses to the same offer.
#include <cinttypes>
#include <cstdio>
#include <string>
#include <string_view>

#include "fuzz/fuzz_input.hpp"
#include "planning_host/console/truth_tail.hpp"

using namespace rig::planning;

namespace {

std::string print(const TruthOffer& o) {
  char buf[160];
  std::string out;
  if (o.pose) {
    std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g %.17g pose\n", o.pose->t_s, o.pose->x_m, o.pose->y_m,
                  o.pose->theta_rad);
    out += buf;
  } else {
    out += "# no pose\n";
  }
  if (!o.world) return out;
  std::snprintf(buf, sizeof buf, "world %" PRIu64 "\n", o.world->revision);
  out += buf;
  for (const WorldEdit& e : o.world->edits) {
    const std::string kind(world_edit_kind_name(e.kind));
    if (e.kind == WorldEdit::Kind::Obstacle)
      std::snprintf(buf, sizeof buf, "world %s %.17g %.17g %.17g\n", kind.c_str(), e.x_cells, e.y_cells, e.side_m);
    else
      std::snprintf(buf, sizeof buf, "world %s %.17g %.17g\n", kind.c_str(), e.x_cells, e.y_cells);
    out += buf;
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  rig::fuzz::FuzzInput in(data, size);
  const std::string_view text = in.rest();
  if (text.size() > kMaxTruthFileBytes) return 0;  // read_truth_file reads no more
  const TruthOffer offer = parse_truth_text(text);
  if (!offer.world) return 0;
  RIG_FUZZ_CHECK(offer.world->edits.size() <= kMaxWorldEdits);
  std::size_t world_lines = 0;
  for (std::size_t at = text.find("\nworld "); at != std::string_view::npos; at = text.find("\nworld ", at + 1))
    ++world_lines;
  RIG_FUZZ_CHECK(offer.world->edits.size() + offer.world->dropped < world_lines + 1);
  TruthOffer kept = offer;
  kept.world->dropped = 0;  // printing leaves out what was dropped
  RIG_FUZZ_CHECK(parse_truth_text(print(kept)) == kept);
  return 0;
}
