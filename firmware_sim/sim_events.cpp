#include "firmware_sim/sim_events.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace rig::sim {
namespace {

// "X,Y" with X, Y >= 0.
std::optional<route::Cell> parse_cell_text(std::string_view t) {
  int x = 0, y = 0;
  char tail = 0;
  const std::string s(t);
  if (std::sscanf(s.c_str(), "%d,%d%c", &x, &y, &tail) != 2 || x < 0 || y < 0) return std::nullopt;
  return route::Cell{x, y};
}

std::optional<int> parse_positive(std::string_view t) {
  const std::string s(t);
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0' || v < 1 || v > 1000000) return std::nullopt;
  return static_cast<int>(v);
}

// WHEN part; "" on success, else what is wrong.
std::string parse_when(std::string_view w, SimEvent& e) {
  if (w.starts_with("sim=")) {
    const std::string s(w.substr(4));
    char* end = nullptr;
    e.at_s = std::strtod(s.c_str(), &end);
    if (s.empty() || *end != '\0' || !std::isfinite(e.at_s) || e.at_s < 0.0)
      return "'" + std::string(w) + "': sim=T needs a time T >= 0 [s]";
    e.when = SimEvent::When::SimTime;
    return "";
  }
  if (w.starts_with("enter=")) {
    std::string_view rest = w.substr(6);
    e.count = 1;
    if (const auto star = rest.find('*'); star != std::string_view::npos) {
      const auto n = parse_positive(rest.substr(star + 1));
      if (!n) return "'" + std::string(w) + "': enter=X,Y*N needs a count N >= 1";
      e.count = *n;
      rest = rest.substr(0, star);
    }
    const auto c = parse_cell_text(rest);
    if (!c) return "'" + std::string(w) + "': enter= needs a cell X,Y";
    e.cell = *c;
    e.when = SimEvent::When::EnterCell;
    return "";
  }
  if (w.starts_with("action=")) {
    const auto n = parse_positive(w.substr(7));
    if (!n) return "'" + std::string(w) + "': action=N needs a count N >= 1";
    e.count = *n;
    e.when = SimEvent::When::ActionStart;
    return "";
  }
  return "'" + std::string(w) + "': the moment must be sim=T, enter=X,Y[*N] or action=N";
}

// WHAT part; "" on success.
std::string parse_what(std::string_view w, SimEvent& e) {
  const auto colon = w.find(':');
  const std::string_view verb = w.substr(0, colon);
  const std::string_view arg = colon == std::string_view::npos ? std::string_view{} : w.substr(colon + 1);
  if (verb == "block" || verb == "unblock") {
    const auto c = parse_cell_text(arg);
    if (!c) return "'" + std::string(w) + "': " + std::string(verb) + ":X,Y needs a cell";
    e.what = verb == "block" ? SimEvent::What::Block : SimEvent::What::Unblock;
    e.target = *c;
    return "";
  }
  if (verb == "hold") {
    if (arg.empty() || arg.size() > 64 || arg.find_first_of(" \t\n") != std::string_view::npos)
      return "'" + std::string(w) + "': hold:NAME needs a name (1..64 characters, no spaces)";
    e.what = SimEvent::What::Hold;
    e.hold_name = std::string(arg);
    return "";
  }
  return "'" + std::string(w) + "': the edit must be block:X,Y, unblock:X,Y or hold:NAME";
}

}  // namespace

std::variant<SimEvent, std::string> parse_sim_event(std::string_view text) {
  SimEvent e;
  e.text = std::string(text);
  const auto colon = text.find(':');
  if (colon == std::string_view::npos)
    return "event '" + e.text + "': expected WHEN:WHAT (e.g. enter=4,9:block:8,9)";
  if (std::string err = parse_when(text.substr(0, colon), e); !err.empty())
    return "event '" + e.text + "': " + err;
  if (std::string err = parse_what(text.substr(colon + 1), e); !err.empty())
    return "event '" + e.text + "': " + err;
  return e;
}

route::Cell cell_at(const camera::Pose2& pose) {
  return {static_cast<int>(std::lround(pose.x_m / route::kCellPitch_m)),
          static_cast<int>(std::lround(-pose.y_m / route::kCellPitch_m))};
}

void SimEventSchedule::fire(Entry& e, double t_s, World& world) {
  e.fired = true;
  std::string outcome = "ok";
  const SimEvent& ev = e.event;
  if (ev.what == SimEvent::What::Hold) {
    pending_holds_.push_back(ev.hold_name);
    outcome = "hold " + ev.hold_name;
  } else {
    const char* verb = ev.what == SimEvent::What::Block ? "block " : "unblock ";
    const CommandResult r =
        world.apply(verb + std::to_string(ev.target.x) + " " + std::to_string(ev.target.y));
    if (!r.ok) outcome = "error: " + r.message;
  }
  char t[32];
  std::snprintf(t, sizeof t, "t=%.3f s ", t_s);
  fired_log_.push_back(t + ev.text + ": " + outcome);
}

void SimEventSchedule::on_step(double t_s, const camera::Pose2& pose, World& world) {
  if (events_.empty()) return;
  const route::Cell c = cell_at(pose);
  int entries_here = -1;  // -1: not a new entry
  if (!last_cell_ || !(*last_cell_ == c)) {
    last_cell_ = c;
    auto it = entries_.begin();
    while (it != entries_.end() && !(it->first == c)) ++it;
    if (it == entries_.end()) it = entries_.insert(entries_.end(), {c, 0});
    entries_here = ++it->second;
  }
  for (Entry& e : events_) {
    if (e.fired) continue;
    const SimEvent& ev = e.event;
    const bool due = (ev.when == SimEvent::When::SimTime && t_s >= ev.at_s) ||
                     (ev.when == SimEvent::When::EnterCell && entries_here >= ev.count &&
                      ev.cell == c);
    if (due) fire(e, t_s, world);
  }
}

void SimEventSchedule::on_action_started(double t_s, World& world) {
  ++actions_started_;
  for (Entry& e : events_)
    if (!e.fired && e.event.when == SimEvent::When::ActionStart && actions_started_ >= e.event.count)
      fire(e, t_s, world);
}

std::optional<std::string> SimEventSchedule::take_hold() {
  if (pending_holds_.empty()) return std::nullopt;
  std::string h = std::move(pending_holds_.front());
  pending_holds_.erase(pending_holds_.begin());
  return h;
}

bool SimEventSchedule::all_fired() const {
  for (const Entry& e : events_)
    if (!e.fired) return false;
  return true;
}

}  // namespace rig::sim
