#include "planning_host/history_map.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace rig::planning {

using route::Cell;
using route::MapError;

bool HistoryMap::records_blocked(Cell c) const {
  for (const auto& e : entries_)
    if (e.cell == c) return true;
  return false;
}

std::vector<Cell> HistoryMap::apply_to(RouteModel& model) const {
  std::vector<Cell> changed;
  for (const auto& e : entries_)
    if (model.set_blocked(e.cell, true)) changed.push_back(e.cell);
  return changed;
}

namespace {
bool distance_in_range(double d_m) { return std::isfinite(d_m) && std::fabs(d_m) <= kMaxHistoryDistance_m; }

// "%.3f" in full, however long (a huge value has hundreds of digits).
std::string format_distance(double d_m) {
  char small[32];
  const int n = std::snprintf(small, sizeof small, "%.3f", d_m);
  if (n >= 0 && static_cast<std::size_t>(n) < sizeof small) return small;
  std::string big(static_cast<std::size_t>(n) + 1, '\0');
  std::snprintf(big.data(), big.size(), "%.3f", d_m);
  big.resize(static_cast<std::size_t>(n));
  return big;
}
}  // namespace

std::string HistoryMap::to_text() const {
  std::string out = "; history map: cells found impassable (planning_host, see history_map.hpp)\n";
  for (const auto& e : entries_) {
    const std::string dist = format_distance(e.distance_m);
    out += "blocked " + std::to_string(e.cell.x) + " " + std::to_string(e.cell.y) + " from=" +
           std::to_string(e.from.x) + "," + std::to_string(e.from.y) + "," + route::dir_letter(e.from.dir) +
           " along=" + std::to_string(e.along_lo) + ".." + std::to_string(e.along_hi) +
           " reason=" + std::string(route::fail_reason_name(e.reason)) + " distance_m=" + dist +
           " when=" + e.when + " source=" + e.source + "\n";
  }
  return out;
}

namespace {
bool to_int(std::string_view t, int& out) {
  auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
  return !t.empty() && ec == std::errc() && p == t.data() + t.size();
}
}  // namespace

std::variant<HistoryMap, MapError> HistoryMap::parse(std::string_view text, std::string_view file) {
  HistoryMap h;
  int line_no = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    auto eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.empty() || line.front() == ';') continue;
    // Tokens separated by spaces, with their 1-based columns.
    std::vector<std::pair<std::string_view, int>> tok;
    for (std::size_t i = 0; i < line.size();) {
      while (i < line.size() && line[i] == ' ') ++i;
      const std::size_t b = i;
      while (i < line.size() && line[i] != ' ') ++i;
      if (i > b) tok.emplace_back(line.substr(b, i - b), static_cast<int>(b) + 1);
    }
    auto err = [&](int col, std::string msg) { return MapError{std::string(file), line_no, col, std::move(msg)}; };
    if (tok.empty()) continue;
    if (tok[0].first != "blocked") return err(tok[0].second, "unknown finding '" + std::string(tok[0].first) + "' (expected 'blocked')");
    HistoryEntry e;
    if (tok.size() < 3 || !to_int(tok[1].first, e.cell.x) || !to_int(tok[2].first, e.cell.y))
      return err(tok.size() > 1 ? tok[1].second : static_cast<int>(line.size()) + 1, "expected the cell as two integers X Y after 'blocked'");
    for (std::size_t i = 3; i < tok.size(); ++i) {
      const auto [t, col] = tok[i];
      const auto eq = t.find('=');
      if (eq == std::string_view::npos) return err(col, "expected key=value, got '" + std::string(t) + "'");
      const auto key = t.substr(0, eq), val = t.substr(eq + 1);
      const int vcol = col + static_cast<int>(eq) + 1;
      if (key == "from") {
        auto s = route::parse_state(val);
        if (!s) return err(vcol, "bad state '" + std::string(val) + "' (expected X,Y,D)");
        e.from = *s;
      } else if (key == "along") {
        const auto dots = val.find("..");
        if (dots == std::string_view::npos || !to_int(val.substr(0, dots), e.along_lo) ||
            !to_int(val.substr(dots + 2), e.along_hi) || e.along_lo > e.along_hi)
          return err(vcol, "bad interval '" + std::string(val) + "' (expected LO..HI with LO <= HI)");
      } else if (key == "reason") {
        auto r = route::parse_fail_reason(val);
        if (!r) return err(vcol, "unknown reason '" + std::string(val) + "'");
        e.reason = *r;
      } else if (key == "distance_m") {
        std::string v(val);
        char* end = nullptr;
        e.distance_m = std::strtod(v.c_str(), &end);
        if (v.empty() || *end != '\0') return err(vcol, "bad distance '" + v + "'");
        if (!distance_in_range(e.distance_m))
          return err(vcol, "distance_m '" + v + "' is not finite or beyond 1e6 m");
      } else if (key == "when") {
        e.when = std::string(val);
      } else if (key == "source") {
        if (val != "exec" && val != "operator") return err(vcol, "source must be exec or operator");
        e.source = std::string(val);
      } else {
        return err(col, "unknown key '" + std::string(key) + "'");
      }
    }
    h.record(std::move(e));
  }
  return h;
}

std::variant<HistoryMap, MapError> HistoryMap::load(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return HistoryMap{};
  std::ifstream in(path, std::ios::binary);
  if (!in) return MapError{path, 0, 0, "cannot open history map"};
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), path);
}

std::optional<std::string> HistoryMap::save(const std::string& path) const {
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    const HistoryEntry& e = entries_[i];
    if (!distance_in_range(e.distance_m))
      return path + ": history entry " + std::to_string(i + 1) + " (cell " + std::to_string(e.cell.x) +
             "," + std::to_string(e.cell.y) + "): distance_m " + format_distance(e.distance_m) +
             " is not finite or beyond 1e6 m; nothing written";
  }
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return "cannot write " + tmp;
    out << to_text();
    if (!out.flush()) return "cannot write " + tmp;
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return "cannot rename " + tmp + " to " + path + ": " + ec.message();
  return std::nullopt;
}

std::string utc_now_iso8601() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

}  // namespace rig::planning
