#include "record/live_follow.hpp"

#include <chrono>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "link/candump_log.hpp"
#include "foxglove/planner_streams.hpp"

namespace rig::record {

using namespace foxglove;

namespace {

std::uint64_t wall_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}

// Reads whole lines as a file grows; a partial last line waits for its newline.
class LineTail {
 public:
  explicit LineTail(std::string path) : path_(std::move(path)) {}
  template <typename F> void poll(F on_line) {
    if (!in_.is_open()) {
      in_.open(path_);
      if (!in_.is_open()) return;
    }
    in_.clear();
    std::string chunk;
    while (std::getline(in_, chunk)) {
      if (in_.eof()) { partial_ += chunk; break; }  // no newline yet
      on_line(partial_ + chunk, ++line_);
      partial_.clear();
    }
    in_.clear();
  }

 private:
  std::string path_, partial_;
  std::ifstream in_;
  int line_ = 0;
};

}  // namespace

std::optional<std::string> serve_run_live(const FollowInputs& in, const foxglove::ServerAccess& access,
                                          const volatile std::sig_atomic_t& stop_flag) {
  FoxgloveServer server;
  const auto map_channel = server.add_channel({"/map", scene_update_schema().name, scene_update_schema().text});
  const auto can_channel = server.add_channel({"/can/frames", can_frame_schema().name, can_frame_schema().text});
  const auto pose_channel = server.add_channel({"/truth/pose", pose_in_frame_schema().name, pose_in_frame_schema().text});
  if (auto why = server.start(access)) return why;
  LineTail candump(in.candump_path);
  std::string last_pose;
  auto last_map = std::chrono::steady_clock::now() - std::chrono::seconds(1);
  while (!stop_flag) {
    if (std::chrono::steady_clock::now() - last_map >= std::chrono::seconds(1)) {
      const auto t = wall_ns();
      server.publish(map_channel, t, map_update(in.map, in.true_blocks, t).dump());
      last_map = std::chrono::steady_clock::now();
    }
    candump.poll([&](const std::string& line, int number) {
      if (line.find_first_not_of(" \t\r") == std::string::npos) return;
      link::CandumpParseError error;
      const auto r = link::parse_candump_line(line, error);
      if (!r) throw std::runtime_error(in.candump_path + ":" + std::to_string(number) + ":" +
                                       std::to_string(error.column) + ": " + std::string(error.message));
      const std::uint64_t t_ns = r->timestamp_us * 1000;
      server.publish(can_channel, t_ns, can_message(t_ns, std::string(r->interface), r->frame, r->direction).dump());
    });
    if (!in.pose_path.empty()) {
      std::ifstream pose(in.pose_path);
      std::string first;
      double t_s = 0, x_m = 0, y_m = 0, theta_rad = 0;
      std::string kind;
      if (std::getline(pose, first) && first != last_pose &&
          (std::istringstream(first) >> t_s >> x_m >> y_m >> theta_rad >> kind) && kind == "pose") {
        const auto t = wall_ns();
        server.publish(pose_channel, t, pose_message(t, x_m, y_m, theta_rad).dump());
        last_pose = first;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return std::nullopt;
}

}  // namespace rig::record
