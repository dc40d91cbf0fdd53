#include "planning_host/learn/trace.hpp"

#include "util/json_text.hpp"

namespace rig::learn {

const TraceValue* TraceEvent::get(std::string_view key) const {
  for (const auto& [k, v] : fields)
    if (k == key) return &v;
  return nullptr;
}

std::string TraceEvent::str(std::string_view key) const {
  const auto* v = get(key);
  if (!v) return {};
  if (const auto* s = std::get_if<std::string>(v)) return *s;
  if (const auto* n = std::get_if<long>(v)) return std::to_string(*n);
  if (const auto* b = std::get_if<bool>(v)) return *b ? "true" : "false";
  return {};
}

long TraceEvent::num(std::string_view key) const {
  const auto* v = get(key);
  if (const auto* n = v ? std::get_if<long>(v) : nullptr) return *n;
  return 0;
}

std::vector<std::string> TraceEvent::list(std::string_view key) const {
  const auto* v = get(key);
  if (const auto* l = v ? std::get_if<std::vector<std::string>>(v) : nullptr) return *l;
  return {};
}

namespace {

std::string join(const std::vector<std::string>& v, std::string_view sep) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) s += sep;
    s += v[i];
  }
  return s;
}

}  // namespace

void TextTrace::emit(const TraceEvent& e) {
  const std::string ind(static_cast<std::size_t>(e.depth) * 4, ' ');
  const std::string& t = e.type;
  if (t == "goal") {
    out_ << "goal " << e.str("goal") << " = " << join(e.list("expansion"), " ∧ ") << "\n"
         << "state " << join(e.list("state"), " ") << "\n";
  } else if (t == "execute") {
    out_ << ind << "  " << e.str("purpose") << ": " << e.str("primitive") << " -> "
         << (e.str("ok") == "true" ? "ok" : "FAILS") << "\n";
  } else if (t == "failure") {
    out_ << ind << e.str("primitive") << " failed in " << join(e.list("state"), " ") << "\n"
         << ind << "  related facts: " << join(e.list("related"), " ") << "\n";
  } else if (t == "hypothesis") {
    out_ << ind << "  (" << e.str("label") << ") " << join(e.list("literals"), " ∧ ");
    const std::string verdict = e.str("verdict");
    if (verdict == "contradiction")
      out_ << ": verification " << join(e.list("plan"), " ∧ ") << " needs "
           << e.str("primitive") << ", which just failed: contradiction";
    else if (verdict == "unplannable")
      out_ << ": no verification can be planned";
    else
      out_ << ": verify by " << join(e.list("plan"), " ∧ ") << " then " << e.str("primitive")
           << " (" << e.num("cost") << " steps)";
    out_ << "\n";
  } else if (t == "ranking") {
    out_ << ind << "  ranked by " << e.str("criterion") << ": " << join(e.list("order"), ", ")
         << "\n";
  } else if (t == "experiment") {
    out_ << ind << "  experiment " << e.num("number") << " for (" << e.str("label") << "): "
         << join(e.list("plan"), " ∧ ") << " then " << e.str("primitive") << "\n";
  } else if (t == "outcome") {
    out_ << ind << "  -> (" << e.str("label") << ") " << e.str("outcome");
    if (!e.str("detail").empty()) out_ << ": " << e.str("detail");
    out_ << "\n";
  } else if (t == "adopted") {
    out_ << ind << "adopted precondition of " << e.str("primitive") << ": "
         << join(e.list("literals"), " ∧ ") << "\n";
  } else if (t == "unexplained") {
    out_ << ind << "no hypothesis explains the failure of " << e.str("primitive") << "\n";
  } else if (t == "repeat") {
    out_ << ind << "repeat with other objects (" << e.str("stage") << "): " << e.str("primitive")
         << " with " << e.str("fact") << "\n";
  } else if (t == "repeat_skipped") {
    out_ << ind << "repeat skipped (" << e.str("stage") << "): " << e.str("detail") << "\n";
  } else if (t == "dropped") {
    out_ << ind << "dropped " << e.str("literal") << " from " << e.str("primitive")
         << ": it succeeds with that fact true\n";
  } else if (t == "replan") {
    out_ << ind << "  re-planned (" << e.str("label") << "): " << join(e.list("plan"), " ∧ ") << "\n";
  } else if (t == "rule") {
    out_ << "rule (" << e.str("stage") << "): " << e.str("rule") << "\n";
  } else if (t == "summary") {
    out_ << "summary: " << e.num("experiments") << " experiments (" << e.num("verifications")
         << " verifications, " << e.num("repeats") << " repeats), " << e.num("primitives")
         << " primitives tried, " << e.num("contradictions") << " contradictions rejected\n";
  } else {
    out_ << ind << t << "\n";
  }
}

namespace {
// A JSON string, quotes included, escaped by nlohmann (util/json_text.hpp).
std::string json_string(std::string_view s) { return rig::json::text(std::string(s)); }
}  // namespace

void RecordingTrace::write_json(std::ostream& out) const {
  out << "{\"schema\": \"rig.learn.trace/1\", \"events\": [\n";
  for (std::size_t i = 0; i < events_.size(); ++i) {
    const auto& e = events_[i];
    out << "  {\"type\": " << json_string(e.type) << ", \"depth\": " << e.depth;
    for (const auto& [k, v] : e.fields) {
      out << ", " << json_string(k) << ": ";
      if (const auto* s = std::get_if<std::string>(&v)) out << json_string(*s);
      else if (const auto* n = std::get_if<long>(&v)) out << *n;
      else if (const auto* b = std::get_if<bool>(&v)) out << (*b ? "true" : "false");
      else {
        const auto& l = std::get<std::vector<std::string>>(v);
        out << '[';
        for (std::size_t j = 0; j < l.size(); ++j)
          out << (j ? ", " : "") << json_string(l[j]);
        out << ']';
      }
    }
    out << '}' << (i + 1 < events_.size() ? "," : "") << "\n";
  }
  out << "]}\n";
}

}  // namespace rig::learn
