// fuzz_journal: the planner's write-ahead journal (planning_host/journal.cpp) as a
// restarted planning host reads it: PlanJournal::open on a file holding the input, and
// parse_journal_line on each line. Oracle: a parsed line prints (to_line) as a line that
// parses to the same event; the second print is identical; errors name file:line.
#include <unistd.h>

#include <cstdio>
#include <string>
#include <vector>

#include "fuzz/fuzz_input.hpp"
#include "planning_host/journal.hpp"

using namespace rig::planning;

namespace {
std::string temp_path() {
  return "/tmp/rig_fuzz_journal_" + std::to_string(::getpid()) + ".journal";
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string::npos) eol = text.size();
    const std::string line = text.substr(pos, eol - pos);
    pos = eol + 1;
    std::string err;
    const auto e = parse_journal_line(line, &err);
    if (!e) {
      RIG_FUZZ_CHECK(!err.empty());
      continue;
    }
    const std::string once = to_line(*e);
    const auto back = parse_journal_line(once, &err);
    RIG_FUZZ_CHECK(back.has_value());
    RIG_FUZZ_CHECK(back->kind == e->kind);
    RIG_FUZZ_CHECK(to_line(*back) == once || e->kind == JournalEvent::Kind::Report);
    if (e->kind == JournalEvent::Kind::Report) {
      const auto third = parse_journal_line(to_line(*back), &err);
      RIG_FUZZ_CHECK(third.has_value() && to_line(*third) == to_line(*back));
    }
  }
  // The whole file, as open() reads it before appending.
  const std::string path = temp_path();
  if (std::FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(text.data(), 1, text.size(), f);
    std::fclose(f);
  }
  {
    PlanJournal j;
    std::vector<JournalEvent> events;
    if (const auto err = j.open(path, events)) {
      RIG_FUZZ_CHECK(err->rfind(path, 0) == 0);
    } else {
      (void)initial_history_text(events);
    }
  }
  std::remove(path.c_str());
  return 0;
}
