// Test helper: reads PROTOCOL.md, the protocol's specification, so that tests compare the
// code against the document (the oracle) rather than against the code's own output.
#pragma once

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "link/candump_log.hpp"

namespace rig::link::testdoc {

// The lines of the first fenced block (```) after the line that starts with `heading`, or
// after a fence opened with ```info (info = heading without the leading "```"). Empty when
// PROTOCOL.md (RIG_PROTOCOL_MD) or the block is missing.
inline std::vector<std::string> fenced_block(const std::string& heading) {
  std::ifstream in(RIG_PROTOCOL_MD);
  std::vector<std::string> lines;
  std::string line;
  bool after_heading = false, inside = false;
  while (std::getline(in, line)) {
    if (inside) {
      if (line.rfind("```", 0) == 0) break;
      lines.push_back(line);
    } else if (line.rfind(heading, 0) == 0) {
      after_heading = true;
      if (heading.rfind("```", 0) == 0) inside = true;
    } else if (after_heading && line.rfind("```", 0) == 0) {
      inside = true;
    }
  }
  return lines;
}

// "id#data" or "(t) id#data" as a frame: candump -L without the interface name.
inline std::optional<CanFrame> frame_of(const std::string& candump_text, std::string* error) {
  std::string text = candump_text;
  if (text.empty() || text[0] != '(') text = "(0.000000) " + text;
  const auto space = text.find(' ');
  text.insert(space + 1, "vcan0 ");
  CandumpParseError e;
  const auto record = parse_candump_line(text, e);
  if (!record) {
    if (error) *error = "'" + candump_text + "': " + std::string(e.message);
    return std::nullopt;
  }
  return record->frame;
}

}  // namespace rig::link::testdoc
