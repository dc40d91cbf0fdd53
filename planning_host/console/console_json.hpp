// The console's messages as text, without a way to throw. Strings in them come from files
// and the wire (a history file's `when=`, a fleet robot's name from the command line, a
// trace note): bytes that are not UTF-8 made nlohmann::json::dump() throw on the planner's
// thread, which ended the planning host, and again on each restart (the journal keeps the
// history). Here they become U+FFFD. Every console message is made text through this.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace rig::planning {

inline std::string console_json_text(const nlohmann::json& j) {
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace rig::planning
