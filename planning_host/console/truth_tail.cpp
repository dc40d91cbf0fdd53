#include "planning_host/console/truth_tail.hpp"

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <sstream>

namespace rig::planning {

namespace {
constexpr auto kPollPeriod = std::chrono::milliseconds(100);
constexpr std::size_t kMaxLineBytes = 256;
}  // namespace

std::optional<TruthPose> parse_truth_line(std::string_view line) {
  if (line.empty() || line[0] == '#') return std::nullopt;
  std::istringstream in{std::string(line)};
  TruthPose p;
  std::string event;
  if (!(in >> p.t_s >> p.x_m >> p.y_m >> p.theta_rad >> event)) return std::nullopt;
  return p;
}

TruthTail::TruthTail(std::string path) : path_(std::move(path)) {
  thread_ = std::jthread([this](std::stop_token stop) {
    std::mutex m;
    std::condition_variable_any cv;
    while (!stop.stop_requested()) {
      if (auto pose = read_pose_file(path_)) {
        std::lock_guard lock(mutex_);
        latest_ = pose;
      }
      std::unique_lock lock(m);
      cv.wait_for(lock, stop, kPollPeriod, [] { return false; });
    }
  });
}

TruthTail::~TruthTail() = default;  // the jthread asks its loop to stop and joins

std::optional<TruthPose> TruthTail::latest() const {
  std::lock_guard lock(mutex_);
  return latest_;
}

std::optional<TruthPose> read_pose_file(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return std::nullopt;
  char line[kMaxLineBytes];
  const bool got = std::fgets(line, sizeof line, f) != nullptr;
  std::fclose(f);
  if (!got) return std::nullopt;
  const std::string_view text(line);
  return parse_truth_line(text.substr(0, text.find('\n')));
}

}  // namespace rig::planning
