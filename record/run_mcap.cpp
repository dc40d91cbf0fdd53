// run_mcap: a finished tools/demo run folder as run.mcap (record/run_recording.hpp lists
// the channels; record/README.md says how to open it in Foxglove or Lichtblick).
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>

#include "record/live_follow.hpp"
#include "record/mcap_reader.hpp"
#include "record/run_recording.hpp"
#include "route/route_cli.hpp"
#include "util/cli.hpp"
#include "util/exit_status.hpp"
#include "util/stop_signal.hpp"

namespace {

namespace fs = std::filesystem;
using rig::record::RecordingInputs;

constexpr const char* kDescription = R"(usage: run_mcap --run DIR --map FILE [--block X,Y]... [--out FILE]
  Turns a finished tools/demo run (DIR: its --out folder) into one MCAP file for Foxglove
  or Lichtblick: the map and planned routes, the planner's belief and estimate and the
  simulator's truth as poses in one frame, the camera's frames, the trace and operator
  commands as logs, DEQ_P/DEQ_E snapshots and every CAN frame of candump.log at its bus
  time. Reads DIR/candump.log, DIR/truth.log (a fleet: DIR/fleet-tasks.txt and
  DIR/truth.NAME.log), DIR/trace.json and DIR/operator.log when present; reads the file
  it wrote back (record/mcap_reader.hpp) before it says it is done.)";

struct Options {
  std::string run_dir, map_path, out_path, foxglove, pose_file;
  std::vector<rig::route::Cell> blocks;
  int camera_every = 4;
};

// The robots of the run: a fleet's from fleet-tasks.txt (NAME:FROM:TO, node k for the k-th),
// else the one robot's truth.log.
std::vector<rig::record::RobotTruth> read_robots(const fs::path& dir) {
  std::vector<rig::record::RobotTruth> robots;
  std::ifstream tasks(dir / "fleet-tasks.txt");
  std::string line;
  while (tasks && std::getline(tasks, line))
    if (!line.empty())
      robots.push_back({line.substr(0, line.find(':')), static_cast<std::uint8_t>(robots.size() + 1), {}});
  if (robots.empty()) robots.push_back({"rig", 1, {}});
  for (auto& r : robots) {
    const fs::path path = robots.size() > 1 || fs::exists(dir / "fleet-tasks.txt")
                              ? dir / ("truth." + r.name + ".log") : dir / "truth.log";
    std::string error;
    auto entries = rig::sim::read_truth_log(path.string(), &error);
    if (!entries) throw std::runtime_error(error.empty() ? path.string() + ": cannot read" : error);
    r.entries = std::move(*entries);
  }
  return robots;
}

RecordingInputs read_inputs(const Options& o) {
  RecordingInputs in;
  const fs::path dir(o.run_dir);
  auto map = rig::route::RouteMap::load(o.map_path);
  if (const auto* e = std::get_if<rig::route::MapError>(&map))
    throw std::runtime_error(e->to_string());
  in.map = std::get<rig::route::RouteMap>(std::move(map));
  in.true_blocks = o.blocks;
  in.camera_every_ticks = o.camera_every;
  std::string error;
  auto can = rig::record::read_can_lines((dir / "candump.log").string(), &error);
  if (!can) throw std::runtime_error(error);
  in.can = std::move(*can);
  in.robots = read_robots(dir);
  if (fs::exists(dir / "trace.json")) {
    in.trace = rig::record::read_trace((dir / "trace.json").string(), in.can, &error);
    if (!in.trace) throw std::runtime_error(error);
  }
  auto texts = rig::record::read_operator_log((dir / "operator.log").string(), &error);
  if (!texts) throw std::runtime_error(error);
  in.texts = std::move(*texts);
  return in;
}

// The file as written, read back by read_mcap (every offset, index and CRC): a recording
// that would not open is an error here, not in the user's viewer.
void check_written(const std::string& path, std::uint64_t messages) {
  std::ifstream in(path, std::ios::binary);
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::string error;
  const auto contents = rig::record::read_mcap(bytes, &error);
  if (!contents) throw std::runtime_error(path + ": " + error);
  if (contents->messages.size() != messages) throw std::runtime_error(path + ": messages lost in writing");
}

// --foxglove: the live view (record/live_follow.hpp).
int serve_live(const Options& o) {
  const auto colon = o.foxglove.rfind(':');
  int port = 0;
  if (colon == std::string::npos || !(std::istringstream(o.foxglove.substr(colon + 1)) >> port) || port <= 0 || port > 65535) {
    std::cerr << "run_mcap: --foxglove '" << o.foxglove << "': expected HOST:PORT (see --help)\n";
    return rig::code(rig::ExitStatus::BadInput);
  }
  try {
    rig::record::FollowInputs in;
    auto map = rig::route::RouteMap::load(o.map_path);
    if (const auto* e = std::get_if<rig::route::MapError>(&map)) throw std::runtime_error(e->to_string());
    in.map = std::get<rig::route::RouteMap>(std::move(map));
    in.true_blocks = o.blocks;
    in.candump_path = (fs::path(o.run_dir) / "candump.log").string();
    in.pose_path = o.pose_file;
    rig::util::catch_stop_signals();
    std::cout << "run_mcap: serving " << o.run_dir << " live on ws://" << o.foxglove << "/ (foxglove.websocket.v1)" << std::endl;
    if (auto why = rig::record::serve_run_live(in, {.host = o.foxglove.substr(0, colon), .port = port, .token = ""}, rig::util::stop_flag())) {
      std::cerr << "run_mcap: --foxglove " << *why << "\n";
      return rig::code(rig::ExitStatus::BadInput);
    }
  } catch (const std::exception& e) {
    std::cerr << "run_mcap: " << e.what() << "\n";
    return rig::code(rig::ExitStatus::BadInput);
  }
  return rig::code(rig::ExitStatus::Ok);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"", "run_mcap"};
  rig::cli::configure(app, kDescription,
                      rig::exit_status_footer({{rig::ExitStatus::Ok, "written"}, {rig::ExitStatus::BadInput, "bad input"}}));
  app.add_option("--run", o.run_dir, "the run's output folder (tools/demo --out)")->type_name("DIR")->required();
  app.add_option("--map", o.map_path, "the route map of the run")->type_name("FILE")->required();
  rig::cli::add_repeated(app, "--block", o.blocks, rig::route::cell_form(),
                         "a cell that was really blocked (drawn and seen by the camera; repeatable)");
  app.add_option("--out", o.out_path, "the file to write (default DIR/run.mcap)")->type_name("FILE");
  app.add_option("--foxglove", o.foxglove,
                 "instead: serve the run live while it runs, over the Foxglove WebSocket protocol on\n"
                 "HOST:PORT (loopback only): /map, /can/frames as DIR/candump.log grows, and\n"
                 "/truth/pose from --pose-file; until SIGTERM or SIGINT")
      ->type_name("HOST:PORT");
  app.add_option("--pose-file", o.pose_file, "with --foxglove: the robot's live pose file (robot --pose-file)")
      ->type_name("FILE");
  rig::cli::add_converted(app, "--camera-every", o.camera_every, rig::cli::range_form<int>("N", 0, 1000),
                          "a camera frame every N ticks of the truth log (default 4: 5 frames/s of the\n"
                          "20 Hz tick); 0 = no camera channel");
  if (const auto status = rig::cli::parse(app, argc, argv, rig::code(rig::ExitStatus::BadInput))) return *status;
  if (o.out_path.empty()) o.out_path = (fs::path(o.run_dir) / "run.mcap").string();
  if (!o.foxglove.empty()) return serve_live(o);
  try {
    const auto start = std::chrono::steady_clock::now();
    const RecordingInputs in = read_inputs(o);
    std::ofstream out(o.out_path, std::ios::binary);
    if (!out) throw std::runtime_error(o.out_path + ": cannot write");
    rig::record::McapWriter writer(out, {"", "rig run_mcap", 256 * 1024});
    const auto counts = rig::record::write_recording(in, writer);
    out.close();
    check_written(o.out_path, counts.messages);
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cout << "run_mcap: " << o.out_path << ": " << counts.messages << " messages in " << counts.chunks
              << " chunks (" << in.can.size() << " CAN frames, " << counts.camera_frames << " camera frames), "
              << fs::file_size(o.out_path) << " bytes in " << wall_s << " s\n";
  } catch (const std::exception& e) {
    std::cerr << "run_mcap: " << e.what() << "\n";
    return rig::code(rig::ExitStatus::BadInput);
  }
  return rig::code(rig::ExitStatus::Ok);
}
