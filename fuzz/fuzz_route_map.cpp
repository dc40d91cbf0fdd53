// fuzz_route_map: RouteMap::parse (route/) on arbitrary text, then the queries the
// planner makes of every cell. Oracle: to_text() parses back to the same map, and
// following the line from any route cell ends at a decision point within width*height.
#include <string>

#include "fuzz/fuzz_input.hpp"
#include "route/route_map.hpp"

using namespace rig::route;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto parsed = RouteMap::parse(text, "fuzz.map");
  if (auto* e = std::get_if<MapError>(&parsed)) {
    RIG_FUZZ_CHECK(e->line >= 1 && e->column >= 0 && !e->message.empty());
    return 0;
  }
  const RouteMap& m = std::get<RouteMap>(parsed);
  RIG_FUZZ_CHECK(m.width() >= 0 && m.height() >= 0);
  const std::string once = m.to_text();
  auto again = RouteMap::parse(once, "again.map");
  RIG_FUZZ_CHECK(std::holds_alternative<RouteMap>(again));
  RIG_FUZZ_CHECK(std::get<RouteMap>(again).to_text() == once);
  const long cells = static_cast<long>(m.width()) * m.height();
  if (cells > 4096) return 0;  // the queries below are O(cells^2)
  for (int y = 0; y < m.height(); ++y)
    for (int x = 0; x < m.width(); ++x) {
      const Cell c{x, y};
      RIG_FUZZ_CHECK(m.route_degree(c) >= 0 && m.route_degree(c) <= 4);
      if (!m.is_route(c)) continue;
      for (Dir d : {Dir::N, Dir::E, Dir::S, Dir::W}) {
        const auto leg = m.next_decision_point({x, y, d});
        if (!leg) continue;
        RIG_FUZZ_CHECK(leg->cells >= 1 && leg->cells <= cells);
        RIG_FUZZ_CHECK(m.is_route(leg->end));
      }
    }
  return 0;
}
