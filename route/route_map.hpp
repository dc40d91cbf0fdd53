// RouteMap: the ASCII route map both hosts read (maps/*.map).
//
// Format: one character per grid cell. '.' (or ' ') is floor without a route; '#', '+',
// '-', '|' are route cells (all four mean the same). A line whose first character is ';'
// is a comment and is not a row. Rows may differ in length; missing cells are floor.
// Any other character is an error reported as "file:line:col: message".
//
// A decision point is a route cell where the robot has a choice or must stop: more than
// two route neighbours, a corner, or a dead end (PAPER.md §3.1). Between decision points
// the robot just follows the line straight on.
//
// Memory: width*height bytes, owned by the map — or, for a view (RouteMap::view), by
// someone else: the firmware's map lives in its configuration sector in flash and is read
// in place, with no copy and no heap. Queries are O(1) except next_decision_point,
// O(cells followed). A view's cells are read-only (set_route on it is refused).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "route/route.hpp"

namespace rig::route {

struct MapError {
  std::string file;
  int line = 0;    // 1-based line in the file
  int column = 0;  // 1-based column; 0 when the error is about the whole file
  std::string message;
  std::string to_string() const;  // "file:line:col: message"
};

// Where following the line from a state ends, and how far it was.
struct Leg {
  Cell end;           // the decision point reached
  int cells = 0;      // cells travelled (>= 1)
};

class RouteMap {
 public:
  RouteMap() = default;
  RouteMap(int width, int height);  // all floor
  // A read-only map over `cells` (width*height bytes, row-major, nonzero = route), which
  // must outlive the map and every copy of it.
  static RouteMap view(int width, int height, const unsigned char* cells);
  RouteMap(const RouteMap& other);
  RouteMap(RouteMap&& other) noexcept;
  RouteMap& operator=(const RouteMap& other);
  RouteMap& operator=(RouteMap&& other) noexcept;
  ~RouteMap() = default;

  // Parses map text; `file` only names the source in errors.
  static std::variant<RouteMap, MapError> parse(std::string_view text, std::string_view file);
  // Reads and parses a file; an unreadable file is a MapError with line 0.
  static std::variant<RouteMap, MapError> load(const std::string& path);

  int width() const { return width_; }
  int height() const { return height_; }
  bool in_bounds(Cell c) const { return c.x >= 0 && c.y >= 0 && c.x < width_ && c.y < height_; }
  bool is_route(Cell c) const { return in_bounds(c) && cells_[index(c)] != 0; }
  void set_route(Cell c, bool route);  // no-op outside the map; asserts on a view
  bool is_view() const { return cells_ != nullptr && cells_ != grid_.data(); }

  bool has_route_towards(Cell c, Dir d) const { return is_route(c) && is_route(step(c, d)); }
  int route_degree(Cell c) const;      // route neighbours of c, 0..4
  bool is_decision_point(Cell c) const;

  // Follows the line from s.cell() in s.dir to the next decision point. nullopt when there
  // is no route ahead of s.
  std::optional<Leg> next_decision_point(State s) const;

  // The map as text in the file format ('#' route, '.' floor), rows joined by '\n'.
  std::string to_text() const;

 private:
  std::size_t index(Cell c) const { return static_cast<std::size_t>(c.y) * width_ + c.x; }
  int width_ = 0;
  int height_ = 0;
  std::vector<unsigned char> grid_;        // owned cells, 1 = route, row-major (empty for a view)
  const unsigned char* cells_ = nullptr;   // what queries read: grid_.data() or the view's
};

}  // namespace rig::route
