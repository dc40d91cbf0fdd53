// ControlConfig: what the control-host firmware is told at flashing time, in its board's
// configuration sector (control_host/board/<board>: lm3s6965evb's is 16 KiB of flash at
// 0x00020000) — what the Linux control host takes as options: its CAN node id, the tick
// rate, the decision point it starts on, and the planner's route map (to know where a
// go-ahead should stop). `control_host mcu-config` writes the sector's file; QEMU's
// -device loader puts it in flash, a real board's flashing tool does the same.
//
// Layout (little-endian, as both machines are): a ControlConfigHeader, then width * height
// cell bytes, row-major, 1 = route, 0 = floor (the RouteMap reads them in place: no copy).
// The checksum (FNV-1a, 32 bits) covers the header up to it and the cells.
//
// Portable; parse_control_config allocates nothing.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include "route/route.hpp"
#include "route/route_map.hpp"
#include "util/text_line.hpp"

namespace rig::firmware {

struct ControlConfigHeader {
  static constexpr std::uint32_t kMagic = 0x46474952;  // "RIGF"
  static constexpr std::uint16_t kVersion = 1;
  std::uint32_t magic = kMagic;
  std::uint16_t version = kVersion;
  std::uint16_t header_bytes = sizeof(ControlConfigHeader);
  std::uint8_t node = 1;            // CAN node id, 1..15 (link::kMaxNodeId)
  std::uint8_t start_dir = 0;       // route::Dir
  std::uint16_t tick_hz = 20;       // [Hz] 1..1000
  std::uint16_t start_x = 0, start_y = 0;  // [cells] a decision point of the map
  std::uint16_t map_width = 0, map_height = 0;  // [cells]
  std::uint32_t cell_bytes = 0;     // map_width * map_height
  std::uint32_t checksum = 0;
};
static_assert(sizeof(ControlConfigHeader) == 28);

struct ControlConfig {
  std::uint8_t node = 1;
  std::uint16_t tick_hz = 20;
  route::State start{};
  route::RouteMap map;  // a view over the sector's cells
};

std::uint32_t control_config_checksum(const ControlConfigHeader& h, std::span<const std::uint8_t> cells);

// The configuration in `sector`, or nullopt with *problem saying what is wrong ("no
// configuration (erased sector)", "checksum ...", "start (3,4) is not a decision point").
// The map views the sector's bytes: `sector` must outlive the result.
std::optional<ControlConfig> parse_control_config(std::span<const std::uint8_t> sector,
                                                  util::TextLine* problem);

}  // namespace rig::firmware
