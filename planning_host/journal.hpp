// PlanJournal: the planning host's write-ahead journal, so a planner killed mid-run
// resumes where it was.
//
// The planner is deterministic (planner.hpp): the same calls give the same state. So the
// journal records the planner's INPUTS, not its state — the start, every request for
// actions, every execution report, every confirmed cancellation, every operator entry —
// and a restarted planning host replays them into a fresh Planner. Each line is written
// and flushed before the planner acts on it (write-ahead), so a SIGKILL loses nothing the
// peer was told.
//
// File format, one event per line:
//   rig-plan-journal 1                         first line
//   start X,Y,D X,Y,D                          present state, goal
//   history LINE                               one finding of the history map the run
//                                              started with (history_map.hpp line format);
//                                              a resumed run plans from these, not from
//                                              the history file, which has grown since
//   request N                                  request_actions(N)
//   report ID ok|REASON DPX DPY D DISTANCE_M [untrusted]   on_exec_report(ID, ...);
//                                            DISTANCE_M signed (route::ExecReport)
//   cancelled ID                               on_cancel_confirmed(ID)
//   operator COMMAND                           an accepted operator command
//                                              (operator_command.hpp, canonical text)
//   question N TEXT                            the planner asked the operator question N
//                                              (--ask-operator); its answer follows as
//                                              `operator answer N CHOICE`. A replay checks
//                                              that the planner asks it again
// Errors name file:line.
#pragma once

#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "route/route.hpp"

namespace rig::planning {

struct JournalEvent {
  enum class Kind : std::uint8_t { Start, History, Request, Report, Cancelled, Operator, Question };
  Kind kind = Kind::Request;
  route::State present{}, goal{};   // Start
  std::uint32_t n = 0;              // Request: count; Report/Cancelled: action id; Question: its number
  route::ExecReport report{};       // Report
  std::string text;                 // History, Operator, Question
};

// The history map a journalled run started with: its History events joined as file text.
std::string initial_history_text(const std::vector<JournalEvent>& events);

std::string to_line(const JournalEvent& e);
// Parses one line (without newline); nullopt + *error on a malformed one.
std::optional<JournalEvent> parse_journal_line(const std::string& line, std::string* error);

class PlanJournal {
 public:
  PlanJournal() = default;
  ~PlanJournal();
  PlanJournal(const PlanJournal&) = delete;
  PlanJournal& operator=(const PlanJournal&) = delete;

  // Reads the events already in `path` (none if it does not exist), then opens it for
  // appending. Returns an error message ("file:line: ...") on failure.
  std::optional<std::string> open(const std::string& path, std::vector<JournalEvent>& existing);
  // Appends and flushes one event. false if the write failed (the error is kept).
  bool append(const JournalEvent& e);
  bool is_open() const { return file_ != nullptr; }
  const std::string& error() const { return error_; }

 private:
  std::FILE* file_ = nullptr;
  std::string path_;
  std::string error_;
};

}  // namespace rig::planning
