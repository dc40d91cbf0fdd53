// trace: what the learner did, as a list of events — printed for the operator and
// written as JSON for tools (schema: planning_host/learn/TRACE.md).
//
// An event is a type plus named fields (string, integer, bool or list of strings). The
// learner emits events into a TraceSink; the sinks here keep no state beyond their
// output stream (text) or the event list (JSON, written once at the end).
#pragma once

#include <ostream>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace rig::learn {

using TraceValue = std::variant<std::string, long, bool, std::vector<std::string>>;

struct TraceEvent {
  std::string type;
  int depth = 0;  // nesting: 0 = goal, 1 = learning inside an experiment, ...
  std::vector<std::pair<std::string, TraceValue>> fields;

  TraceEvent& set(std::string key, TraceValue v) {
    fields.emplace_back(std::move(key), std::move(v));
    return *this;
  }
  const TraceValue* get(std::string_view key) const;
  std::string str(std::string_view key) const;                // "" when absent
  long num(std::string_view key) const;                       // 0 when absent
  std::vector<std::string> list(std::string_view key) const;  // {} when absent
};

class TraceSink {
 public:
  virtual ~TraceSink() = default;
  virtual void emit(const TraceEvent& e) = 0;
};

// Prints one or a few human lines per event, indented by depth.
class TextTrace final : public TraceSink {
 public:
  explicit TextTrace(std::ostream& out) : out_(out) {}
  void emit(const TraceEvent& e) override;

 private:
  std::ostream& out_;
};

// Keeps every event (also for tests to inspect); write_json() writes
// {"schema": "rig.learn.trace/1", "events": [...]}.
class RecordingTrace final : public TraceSink {
 public:
  void emit(const TraceEvent& e) override { events_.push_back(e); }
  const std::vector<TraceEvent>& events() const { return events_; }
  void write_json(std::ostream& out) const;

 private:
  std::vector<TraceEvent> events_;
};

// Sends each event to two sinks (either may be null).
class TeeTrace final : public TraceSink {
 public:
  TeeTrace(TraceSink* a, TraceSink* b) : a_(a), b_(b) {}
  void emit(const TraceEvent& e) override {
    if (a_) a_->emit(e);
    if (b_) b_->emit(e);
  }

 private:
  TraceSink* a_;
  TraceSink* b_;
};

}  // namespace rig::learn
