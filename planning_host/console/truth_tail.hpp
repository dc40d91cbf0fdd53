// TruthTail: the simulator's true pose for the console — what the planner cannot know,
// drawn as "truth" beside its belief. The robot process offers it in a pose file
// (firmware_sim robot --pose-file: one line "t_s x_m y_m theta_rad pose", replaced by
// rename every 100 ms), a file so that it crosses the rig's network namespaces and the
// VM's shared filesystem. A thread of its own reads the file every 100 ms; the planner's
// thread only copies the latest pose (latest() holds a mutex for a copy), so it never
// waits on the file.
#pragma once

#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>

namespace rig::planning {

struct TruthPose {
  double t_s = 0;        // the robot's sim time [s]
  double x_m = 0;        // world frame: X east, Y north [m]; cell (cx, cy) centre at (0.5 cx, -0.5 cy)
  double y_m = 0;
  double theta_rad = 0;  // heading, counter-clockwise from east [rad]
  friend bool operator==(const TruthPose&, const TruthPose&) = default;
};

// One pose line (or a truth-log line: same first fields); nullopt for a comment or a
// malformed line.
std::optional<TruthPose> parse_truth_line(std::string_view line);
// The pose in a pose file; nullopt when there is none (not offered yet) or it is malformed.
std::optional<TruthPose> read_pose_file(const std::string& path);

class TruthTail {
 public:
  explicit TruthTail(std::string path);  // the file may not exist yet
  ~TruthTail();
  TruthTail(const TruthTail&) = delete;
  TruthTail& operator=(const TruthTail&) = delete;
  std::optional<TruthPose> latest() const;

 private:
  std::string path_;
  mutable std::mutex mutex_;
  std::optional<TruthPose> latest_;
  std::jthread thread_;
};

}  // namespace rig::planning
