// learn_wire: the payloads of the two large messages of learning by experiment
// (PROTOCOL.md §13): the planner assigns one primitive (a ground action, as text), the
// executing end answers with its report and the facts it observes after it.
//
//   LearnAssign  planner -> control host  [primitive u32][experiment u16][len u8][action text]
//   LearnReport  control host -> planner  [primitive u32][flags u8][len u16][facts text]
//                flags bit 0: applied (the true precondition held), bit 1: answered from the
//                log (the primitive had been applied before; the world was not touched).
// Exactly once (PROTOCOL.md §13): primitive numbers increase by one per primitive; the
// executing end applies a number only when it is the next one, and answers a repeat of the
// last one from its log. Multi-byte fields little-endian. Allocation-free: fixed buffers.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "link/messages.hpp"

namespace rig::link {

constexpr std::size_t kMaxLearnActionText = 255;  // "(pick ball0 rooma left)"
constexpr std::size_t kLearnAssignHeader = 7;
constexpr std::size_t kLearnReportHeader = 7;
constexpr std::size_t kMaxLearnFactsText = kMaxLargeMessage - kLearnReportHeader;

struct LearnAssign {
  std::uint32_t primitive = 0;   // 1, 2, ... per learning run
  std::uint16_t experiment = 0;  // the learner's experiment count when it was sent (trace only)
  std::string_view action;       // points into the decoded bytes or the caller's text
};

struct LearnReport {
  std::uint32_t primitive = 0;
  bool applied = false;
  bool from_log = false;
  std::string_view facts;  // "(at-robby rooma) (free left)": every true atom, space-separated
};

using LearnBuffer = std::array<std::uint8_t, kMaxLargeMessage>;

// The bytes written into `out` (0: the text does not fit its field).
std::size_t encode_learn_assign(const LearnAssign& m, LearnBuffer& out);
std::size_t encode_learn_report(const LearnReport& m, LearnBuffer& out);
// "" on success, else what is wrong, naming the field. The views point into `bytes`.
std::string_view decode_learn_assign(std::span<const std::uint8_t> bytes, LearnAssign& out);
std::string_view decode_learn_report(std::span<const std::uint8_t> bytes, LearnReport& out);

}  // namespace rig::link
