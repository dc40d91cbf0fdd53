#include "planning_host/journal.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

namespace rig::planning {

namespace {
constexpr const char* kHeader = "rig-plan-journal 1";

std::string state_text(route::State s) {
  return std::to_string(s.x) + "," + std::to_string(s.y) + "," + route::dir_letter(s.dir);
}
}  // namespace

std::string to_line(const JournalEvent& e) {
  std::ostringstream o;
  switch (e.kind) {
    case JournalEvent::Kind::Start:
      o << "start " << state_text(e.present) << " " << state_text(e.goal);
      break;
    case JournalEvent::Kind::History: o << "history " << e.text; break;
    case JournalEvent::Kind::Request: o << "request " << e.n; break;
    case JournalEvent::Kind::Report:
      o << "report " << e.n << " "
        << (e.report.ok ? std::string("ok") : std::string(route::fail_reason_name(e.report.reason)))
        << " " << e.report.last_decision_point.x << " " << e.report.last_decision_point.y << " "
        << route::dir_letter(e.report.heading) << " " << e.report.distance_since_dp_m;
      if (!e.report.position_trusted) o << " untrusted";
      break;
    case JournalEvent::Kind::Cancelled: o << "cancelled " << e.n; break;
    case JournalEvent::Kind::Operator: o << "operator " << e.text; break;
    case JournalEvent::Kind::Question: o << "question " << e.n << " " << e.text; break;
  }
  return o.str();
}

std::optional<JournalEvent> parse_journal_line(const std::string& line, std::string* error) {
  std::istringstream in(line);
  std::string word;
  in >> word;
  JournalEvent e;
  auto fail = [&](const std::string& why) -> std::optional<JournalEvent> {
    if (error) *error = why;
    return std::nullopt;
  };
  if (word == "start") {
    std::string a, b;
    in >> a >> b;
    auto p = route::parse_state(a), g = route::parse_state(b);
    if (!p || !g) return fail("start needs two states X,Y,D");
    e.kind = JournalEvent::Kind::Start;
    e.present = *p;
    e.goal = *g;
  } else if (word == "history" || word == "operator") {
    e.kind = word == "history" ? JournalEvent::Kind::History : JournalEvent::Kind::Operator;
    std::getline(in >> std::ws, e.text);
    if (e.text.empty()) return fail(word + (word == "history" ? " needs a history map line" : " needs a command"));
    return e;
  } else if (word == "question") {
    e.kind = JournalEvent::Kind::Question;
    if (!(in >> e.n) || e.n == 0) return fail("question needs a number >= 1");
    std::getline(in >> std::ws, e.text);
    return e;
  } else if (word == "request" || word == "cancelled") {
    e.kind = word == "request" ? JournalEvent::Kind::Request : JournalEvent::Kind::Cancelled;
    if (!(in >> e.n)) return fail(word + " needs a number");
  } else if (word == "report") {
    std::string verdict, heading;
    e.kind = JournalEvent::Kind::Report;
    if (!(in >> e.n >> verdict >> e.report.last_decision_point.x >>
          e.report.last_decision_point.y >> heading >> e.report.distance_since_dp_m))
      return fail("report needs ID VERDICT DPX DPY D DISTANCE_M");
    auto d = heading.size() == 1 ? route::dir_from_letter(heading[0]) : std::nullopt;
    if (!d) return fail("report heading must be N, E, S or W");
    e.report.heading = *d;
    if (verdict == "ok") {
      e.report.ok = true;
      e.report.reason = route::FailReason::None;
    } else {
      auto r = route::parse_fail_reason(verdict);
      if (!r) return fail("unknown fail reason '" + verdict + "'");
      e.report.ok = false;
      e.report.reason = *r;
    }
    std::string mark;
    if (in >> mark) {
      if (mark != "untrusted") return fail("unexpected '" + mark + "' after the report's distance");
      e.report.position_trusted = false;
    }
  } else {
    return fail("unknown journal event '" + word + "'");
  }
  std::string extra;
  if (in >> extra) return fail("unexpected '" + extra + "' at the end of the line");
  return e;
}

std::string initial_history_text(const std::vector<JournalEvent>& events) {
  std::string text;
  for (const JournalEvent& e : events)
    if (e.kind == JournalEvent::Kind::History) text += e.text + "\n";
  return text;
}

PlanJournal::~PlanJournal() {
  if (file_) std::fclose(file_);
}

std::optional<std::string> PlanJournal::open(const std::string& path,
                                             std::vector<JournalEvent>& existing) {
  path_ = path;
  existing.clear();
  bool fresh = true;
  {
    std::ifstream in(path);
    if (in) {
      std::string line;
      int n = 0;
      while (std::getline(in, line)) {
        ++n;
        if (n == 1) {
          if (line != kHeader)
            return path + ":1: not a planning journal (expected '" + kHeader + "')";
          fresh = false;
          continue;
        }
        if (line.empty()) continue;
        std::string why;
        auto e = parse_journal_line(line, &why);
        // A torn last line (the process died mid-write) is dropped; anything else is an error.
        if (!e) {
          if (in.peek() == EOF) break;
          return path + ":" + std::to_string(n) + ": " + why;
        }
        existing.push_back(*e);
      }
    }
  }
  file_ = std::fopen(path.c_str(), "a");
  if (!file_) return path + ": cannot open journal for appending: " + std::strerror(errno);
  if (fresh && std::fprintf(file_, "%s\n", kHeader) < 0) return path + ": cannot write";
  std::fflush(file_);
  return std::nullopt;
}

bool PlanJournal::append(const JournalEvent& e) {
  if (!file_) return false;
  const std::string line = to_line(e) + "\n";
  if (std::fputs(line.c_str(), file_) < 0 || std::fflush(file_) != 0) {
    error_ = path_ + ": journal write failed: " + std::strerror(errno);
    return false;
  }
  return true;
}

}  // namespace rig::planning
