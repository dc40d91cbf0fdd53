#include "control_host/firmware/control_config.hpp"

#include <cstring>

namespace rig::firmware {

namespace {

std::uint32_t fnv1a(std::uint32_t h, const std::uint8_t* p, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 16777619u;
  return h;
}

std::nullopt_t fail(util::TextLine* problem, std::string_view why) {
  if (problem) problem->clear(), problem->str(why);
  return std::nullopt;
}

}  // namespace

std::uint32_t control_config_checksum(const ControlConfigHeader& h, std::span<const std::uint8_t> cells) {
  const std::uint32_t head = fnv1a(2166136261u, reinterpret_cast<const std::uint8_t*>(&h),
                                   offsetof(ControlConfigHeader, checksum));
  return fnv1a(head, cells.data(), cells.size());
}

std::optional<ControlConfig> parse_control_config(std::span<const std::uint8_t> sector,
                                                  util::TextLine* problem) {
  ControlConfigHeader h;
  if (sector.size() < sizeof h) return fail(problem, "configuration sector smaller than its header");
  std::memcpy(&h, sector.data(), sizeof h);
  if (h.magic == 0xFFFFFFFFu || h.magic == 0)
    return fail(problem, "no configuration (erased sector): flash one made by control_host mcu-config");
  if (h.magic != ControlConfigHeader::kMagic) return fail(problem, "configuration: bad magic");
  if (h.version != ControlConfigHeader::kVersion || h.header_bytes != sizeof h)
    return fail(problem, "configuration of another version: make it again with this build's control_host mcu-config");
  const std::size_t cells = static_cast<std::size_t>(h.map_width) * h.map_height;
  if (h.map_width == 0 || h.map_height == 0 || h.cell_bytes != cells)
    return fail(problem, "configuration: map size and cell count disagree");
  if (cells > sector.size() - sizeof h) return fail(problem, "configuration: map larger than the sector");
  const std::span<const std::uint8_t> cell_span = sector.subspan(sizeof h, cells);
  if (h.checksum != control_config_checksum(h, cell_span)) return fail(problem, "configuration: bad checksum");
  if (h.node < 1 || h.node > 15) return fail(problem, "configuration: node not in 1..15");
  if (h.tick_hz < 1 || h.tick_hz > 1000) return fail(problem, "configuration: tick rate not in 1..1000 Hz");
  if (h.start_dir > 3) return fail(problem, "configuration: start heading not N, E, S or W");
  ControlConfig c;
  c.node = h.node;
  c.tick_hz = h.tick_hz;
  c.start = {h.start_x, h.start_y, static_cast<route::Dir>(h.start_dir)};
  c.map = route::RouteMap::view(h.map_width, h.map_height, cell_span.data());
  if (!c.map.is_decision_point(c.start.cell())) {
    if (problem)
      problem->clear(), problem->str("configuration: start (").num(c.start.x).str(",").num(c.start.y)
          .str(") is not a decision point of its map");
    return std::nullopt;
  }
  return c;
}

}  // namespace rig::firmware
