// The fleet's robot colours: one place for every picture of a fleet, run.png
// (tools/render_run) and the operator console (planning_host fleet-serve --console, which
// sends each robot's colour to the page). The k-th robot (0-based, in --robot order) has
// fleet_colour(k); after 15 robots the colours repeat.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

namespace rig::util {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};

inline constexpr std::array<Rgb, 15> kFleetColours = {{
    {20, 90, 200},  {40, 160, 40},  {170, 40, 170}, {220, 140, 20}, {0, 140, 140},
    {200, 80, 0},   {20, 60, 120},  {230, 90, 90},  {110, 110, 20}, {90, 40, 200},
    {60, 60, 60},   {190, 190, 0},  {200, 100, 160}, {120, 180, 100}, {140, 40, 40},
}};

constexpr Rgb fleet_colour(std::size_t k) { return kFleetColours[k % kFleetColours.size()]; }

// "#rrggbb", for the page.
inline std::string hex(Rgb c) {
  char s[8];
  std::snprintf(s, sizeof s, "#%02x%02x%02x", c.r, c.g, c.b);
  return s;
}

}  // namespace rig::util
