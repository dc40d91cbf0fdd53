// What start-up (startup.cpp) and the drivers (board.cpp) of this board share.
#pragma once

#include <cstdint>

#include "control_host/board/board.hpp"

namespace rig::board {

// The unused part of the main stack holds this word (painted by Reset_Handler).
constexpr std::uint32_t kStackPaint = 0xA5A5A5A5u;

// Writes `r` (its cause, registers; the reset count is the board's) to the reset record
// and resets the chip. Safe to call from any handler: touches nothing but the record and
// the system control block.
[[noreturn]] void record_and_reset(const ResetRecord& r);

}  // namespace rig::board
