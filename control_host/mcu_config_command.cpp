#include "control_host/mcu_config_command.hpp"

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <optional>

#include "control_host/firmware/control_config.hpp"
#include "link/messages.hpp"
#include "route/route_cli.hpp"
#include "util/cli.hpp"
#include "util/exit_status.hpp"

namespace rig::control {

namespace {

const char* const kDescription =
    "usage: control_host mcu-config --map FILE --start X,Y,D --out FILE [options]\n"
    "\n"
    "Writes the control-host firmware's configuration sector: what `control_host serve`\n"
    "takes as options (node id, tick rate, start state, the planner's route map). Flash it\n"
    "at the board's configuration sector; under QEMU (lm3s6965evb):\n"
    "  -device loader,file=FILE,addr=0x20000\n";

// The board's sector size (lm3s6965evb.ld: CONFIG_SECTOR_BYTES).
constexpr std::size_t kSectorBytes = 16 * 1024;

}  // namespace

int run_mcu_config_command(const std::vector<std::string>& args) {
  std::string map_path, out_path;
  std::optional<route::State> start;
  int node = 1;
  int tick_hz = 20;
  CLI::App app{"", "control_host mcu-config"};
  cli::configure(app, kDescription,
                 exit_status_footer({{ExitStatus::Ok, "written"}, {ExitStatus::BadInput, "bad input (nothing written)"}}));
  app.add_option("--map", map_path, "the planner's route map")->type_name("FILE")->required();
  cli::add_converted(app, "--start", start, route::state_form(), "the decision point and heading the robot stands on")
      ->required();
  app.add_option("--out", out_path, "the sector's file")->type_name("FILE")->required();
  cli::add_converted(app, "--node", node,
                     cli::number_form<int>("N", "1..15", [](int n) { return n >= 1 && n <= link::kMaxNodeId; }),
                     "the control host's CAN node id, 1..15 (default 1)");
  cli::add_converted(app, "--tick-hz", tick_hz,
                     cli::number_form<int>("HZ", "1..1000", [](int hz) { return hz >= 1 && hz <= 1000; }),
                     "control tick [Hz] (default 20)");
  if (const auto status = cli::parse(app, args, code(ExitStatus::BadInput))) return *status;
  const auto bad = [](const std::string& why) {
    std::cerr << "control_host mcu-config: " << why << "\n";
    return code(ExitStatus::BadInput);
  };
  auto loaded = route::RouteMap::load(map_path);
  if (auto* e = std::get_if<route::MapError>(&loaded)) return bad(e->to_string());
  const route::RouteMap map = std::get<route::RouteMap>(std::move(loaded));
  if (!map.is_decision_point(start->cell()))
    return bad("--start " + route::to_string(*start) + " is not a decision point of " + map_path);
  if (map.width() > 0xFFFF || map.height() > 0xFFFF)
    return bad(map_path + ": map larger than 65535 cells a side");
  firmware::ControlConfigHeader h;
  h.node = static_cast<std::uint8_t>(node);
  h.tick_hz = static_cast<std::uint16_t>(tick_hz);
  h.start_x = static_cast<std::uint16_t>(start->x);
  h.start_y = static_cast<std::uint16_t>(start->y);
  h.start_dir = static_cast<std::uint8_t>(start->dir);
  h.map_width = static_cast<std::uint16_t>(map.width());
  h.map_height = static_cast<std::uint16_t>(map.height());
  std::vector<std::uint8_t> cells;
  for (int y = 0; y < map.height(); ++y)
    for (int x = 0; x < map.width(); ++x) cells.push_back(map.is_route({x, y}) ? 1 : 0);
  h.cell_bytes = static_cast<std::uint32_t>(cells.size());
  if (sizeof h + cells.size() > kSectorBytes)
    return bad(map_path + ": " + std::to_string(map.width()) + "x" + std::to_string(map.height()) +
               " cells do not fit the board's " + std::to_string(kSectorBytes) + "-byte configuration sector");
  h.checksum = firmware::control_config_checksum(h, cells);
  std::ofstream out(out_path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(&h), sizeof h);
  out.write(reinterpret_cast<const char*>(cells.data()), static_cast<std::streamsize>(cells.size()));
  out.close();
  if (!out) return bad(out_path + ": cannot write: " + std::strerror(errno));
  return code(ExitStatus::Ok);
}

}  // namespace rig::control
