#include "route/route.hpp"

#include <array>
#include <charconv>

namespace rig::route {

char dir_letter(Dir d) { return "NESW"[static_cast<int>(d)]; }

double heading_rad(Dir d) {
  constexpr double kPi = 3.14159265358979323846;
  switch (d) {
    case Dir::E: return 0.0;
    case Dir::N: return 0.5 * kPi;
    case Dir::W: return kPi;
    case Dir::S: return -0.5 * kPi;
  }
  return 0.0;
}

std::optional<Dir> dir_from_letter(char c) {
  switch (c) {
    case 'N': case 'n': return Dir::N;
    case 'E': case 'e': return Dir::E;
    case 'S': case 's': return Dir::S;
    case 'W': case 'w': return Dir::W;
    default: return std::nullopt;
  }
}

std::string to_string(State s) {
  return "S(" + std::to_string(s.x) + "," + std::to_string(s.y) + "," + dir_letter(s.dir) + ")";
}

namespace {
bool parse_int(std::string_view t, int& out) {
  if (t.empty()) return false;
  auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
  return ec == std::errc() && p == t.data() + t.size();
}
}  // namespace

std::optional<State> parse_state(std::string_view text) {
  const auto c1 = text.find(',');
  if (c1 == std::string_view::npos) return std::nullopt;
  const auto c2 = text.find(',', c1 + 1);
  if (c2 == std::string_view::npos) return std::nullopt;
  State s;
  if (!parse_int(text.substr(0, c1), s.x) || !parse_int(text.substr(c1 + 1, c2 - c1 - 1), s.y))
    return std::nullopt;
  const auto d = text.substr(c2 + 1);
  if (d.size() != 1) return std::nullopt;
  const auto dir = dir_from_letter(d[0]);
  if (!dir || s.x < 0 || s.y < 0) return std::nullopt;
  s.dir = *dir;
  return s;
}

std::optional<Cell> parse_cell(std::string_view text) {
  const auto c = text.find(',');
  if (c == std::string_view::npos) return std::nullopt;
  Cell cell;
  if (!parse_int(text.substr(0, c), cell.x) || !parse_int(text.substr(c + 1), cell.y))
    return std::nullopt;
  if (cell.x < 0 || cell.y < 0) return std::nullopt;
  return cell;
}

namespace {
constexpr std::array<std::string_view, kActionCount> kActionNames = {
    "go-ahead", "turn-left", "turn-right", "turn-around", "stop"};
constexpr std::array<std::string_view, static_cast<std::size_t>(kLastFailReason) + 1> kReasonNames = {
    "none", "line-ended", "obstacle", "timeout", "line-lost", "cancelled", "interrupted",
    "target-not-ahead"};
}  // namespace

std::string_view action_name(Action a) {
  const auto i = static_cast<std::size_t>(a);
  return i < kActionNames.size() ? kActionNames[i] : "invalid";
}

std::optional<Action> parse_action(std::string_view name) {
  for (std::size_t i = 0; i < kActionNames.size(); ++i)
    if (kActionNames[i] == name) return static_cast<Action>(i);
  return std::nullopt;
}

std::string_view fail_reason_name(FailReason r) {
  const auto i = static_cast<std::size_t>(r);
  return i < kReasonNames.size() ? kReasonNames[i] : "invalid";
}

std::optional<FailReason> parse_fail_reason(std::string_view name) {
  for (std::size_t i = 0; i < kReasonNames.size(); ++i)
    if (kReasonNames[i] == name) return static_cast<FailReason>(i);
  return std::nullopt;
}

}  // namespace rig::route
