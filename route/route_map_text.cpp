// RouteMap's text side: parsing the map file format and writing it (Linux; the firmware
// reads its map as cells from its configuration sector and links none of this).
#include "route/route_map.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace rig::route {

std::string MapError::to_string() const {
  std::string s = file + ":" + std::to_string(line);
  if (column > 0) s += ":" + std::to_string(column);
  return s + ": " + message;
}

std::variant<RouteMap, MapError> RouteMap::parse(std::string_view text, std::string_view file) {
  struct Row {
    std::string_view cells;
    int line;
  };
  std::vector<Row> rows;
  int line_no = 0;
  std::size_t width = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    auto eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    std::string_view line = text.substr(pos, eol - pos);
    ++line_no;
    pos = eol + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (!line.empty() && line.front() == ';') continue;
    while (!line.empty() && line.back() == ' ') line.remove_suffix(1);
    if (eol == text.size() && line.empty()) break;  // no row after the last newline
    for (std::size_t i = 0; i < line.size(); ++i) {
      const char c = line[i];
      if (c == '.' || c == ' ' || c == '#' || c == '+' || c == '-' || c == '|') continue;
      std::string shown = (c >= 0x21 && c < 0x7f) ? std::string("'") + c + "'"
                                                   : "byte 0x" + [c] {
                                                       char b[3];
                                                       std::snprintf(b, sizeof b, "%02x", static_cast<unsigned char>(c));
                                                       return std::string(b);
                                                     }();
      return MapError{std::string(file), line_no, static_cast<int>(i) + 1,
                      "unexpected character " + shown +
                          " (expected '.' floor or one of '#', '+', '-', '|' route)"};
    }
    rows.push_back({line, line_no});
    width = std::max(width, line.size());
  }
  // Trailing empty rows carry no cells.
  while (!rows.empty() && rows.back().cells.empty()) rows.pop_back();
  if (rows.empty() || width == 0)
    return MapError{std::string(file), line_no, 0, "map has no rows"};
  constexpr std::size_t kMaxSide = 1 << 14;
  if (width > kMaxSide || rows.size() > kMaxSide)
    return MapError{std::string(file), rows.size() > kMaxSide ? rows[kMaxSide].line : rows[0].line,
                    0, "map larger than 16384 x 16384 cells"};
  RouteMap map(static_cast<int>(width), static_cast<int>(rows.size()));
  int routes = 0;
  for (std::size_t y = 0; y < rows.size(); ++y)
    for (std::size_t x = 0; x < rows[y].cells.size(); ++x) {
      const char c = rows[y].cells[x];
      if (c != '.' && c != ' ') {
        map.set_route({static_cast<int>(x), static_cast<int>(y)}, true);
        ++routes;
      }
    }
  if (routes == 0) return MapError{std::string(file), rows.front().line, 0, "map has no route cells"};
  return map;
}

std::variant<RouteMap, MapError> RouteMap::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return MapError{path, 0, 0, "cannot open map file"};
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), path);
}

std::string RouteMap::to_text() const {
  std::string out;
  out.reserve(static_cast<std::size_t>(width_ + 1) * height_);
  for (int y = 0; y < height_; ++y) {
    for (int x = 0; x < width_; ++x) out += is_route({x, y}) ? '#' : '.';
    if (y + 1 < height_) out += '\n';
  }
  return out;
}

}  // namespace rig::route
