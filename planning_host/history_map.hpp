// HistoryMap (PAPER.md §3.1): what the planner has learnt about the environment while
// executing — which cells turned out impassable, where, when and on what evidence — kept
// in a text file so a later run starts from it.
//
// File format, one finding per line, ';' starts a comment line:
//   blocked X Y from=X,Y,D along=LO..HI reason=NAME distance_m=M when=ISO8601 source=exec|operator
// X Y          the cell found impassable (where)
// from, along  the last decision point passed with the heading, and the robot's position
//              at the finding as cells travelled from it along the heading (the paper's
//              S(?, y, dir) interval); along=0..0 for an operator finding
// reason, distance_m   the evidence: the execution report's fail reason and odometry
// when         UTC time of the finding; source: who reported it
// Unknown keys are errors (a typo must not silently drop evidence). Errors name
// file:line:col. Memory: one small record per finding.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "planning_host/route_model.hpp"
#include "route/route.hpp"
#include "route/route_map.hpp"

namespace rig::planning {

// A finding's odometry must be finite and at most this far from its decision point
// (1000 km: far beyond any map, whose coordinates are 16-bit cells). parse() rejects and
// save() refuses anything else, so every saved file loads back.
constexpr double kMaxHistoryDistance_m = 1e6;  // [m]

struct HistoryEntry {
  route::Cell cell;                        // what was found impassable
  route::State from;                       // last decision point passed, heading
  int along_lo = 0, along_hi = 0;          // robot position interval [cells from `from`]
  route::FailReason reason = route::FailReason::None;
  double distance_m = 0.0;                 // odometry since `from` [m]
  std::string when;                        // ISO 8601 UTC
  std::string source = "exec";             // "exec" or "operator"
  friend bool operator==(const HistoryEntry&, const HistoryEntry&) = default;
};

class HistoryMap {
 public:
  void record(HistoryEntry e) { entries_.push_back(std::move(e)); }
  // Drops every finding about the cell (the operator says it is passable again).
  // Returns how many were dropped.
  std::size_t forget(route::Cell c) { return std::erase_if(entries_, [&](const HistoryEntry& e) { return e.cell == c; }); }
  const std::vector<HistoryEntry>& entries() const { return entries_; }
  bool records_blocked(route::Cell c) const;
  // Marks every recorded cell impassable in the model; returns the cells that changed.
  std::vector<route::Cell> apply_to(RouteModel& model) const;

  std::string to_text() const;
  static std::variant<HistoryMap, route::MapError> parse(std::string_view text, std::string_view file);
  // A missing file is an empty history (the first run); an unreadable or bad one an error.
  static std::variant<HistoryMap, route::MapError> load(const std::string& path);
  // Writes atomically (temporary file, then rename). Error message on failure, also when
  // an entry could not be read back (distance_m not finite or beyond kMaxHistoryDistance_m):
  // then nothing is written.
  std::optional<std::string> save(const std::string& path) const;

 private:
  std::vector<HistoryEntry> entries_;
};

// The current UTC time as ISO 8601 ("2026-12-14T17:03:05Z").
std::string utc_now_iso8601();

}  // namespace rig::planning
