// fuzz_history_map: HistoryMap::parse (planning_host/history_map.cpp) on arbitrary text,
// and applying it to a model. Oracle: what parses saves as text that parses back to the
// same findings (up to distance_m's 3 decimals: the second round is exact).
#include <cmath>
#include <string>

#include "fuzz/fuzz_input.hpp"
#include "planning_host/history_map.hpp"

using namespace rig;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto parsed = planning::HistoryMap::parse(text, "fuzz.history");
  if (auto* e = std::get_if<route::MapError>(&parsed)) {
    RIG_FUZZ_CHECK(e->line >= 1 && e->column >= 1 && !e->message.empty());
    return 0;
  }
  const auto& h = std::get<planning::HistoryMap>(parsed);
  for (const auto& e : h.entries())
    RIG_FUZZ_CHECK(std::isfinite(e.distance_m) && std::fabs(e.distance_m) <= planning::kMaxHistoryDistance_m);
  const std::string once = h.to_text();
  auto again = planning::HistoryMap::parse(once, "once.history");
  RIG_FUZZ_CHECK(std::holds_alternative<planning::HistoryMap>(again));
  const auto& h2 = std::get<planning::HistoryMap>(again);
  RIG_FUZZ_CHECK(h2.entries().size() == h.entries().size());
  RIG_FUZZ_CHECK(h2.to_text() == once);
  // The planner marks every finding in its model: cells off the map must be harmless.
  static const route::RouteMap map = [] {
    auto m = route::RouteMap::load(RIG_MAPS_DIR "/etl1975.map");
    return std::get<route::RouteMap>(m);
  }();
  planning::RouteModel model(map);
  for (const auto& c : h.apply_to(model)) RIG_FUZZ_CHECK(model.blocked(c));
  return 0;
}
