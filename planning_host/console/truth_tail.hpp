// TruthTail: what the simulator knows and the planner cannot, for the console. The robot
// process offers it in a truth file (firmware_sim robot --pose-file), a file so that it
// crosses the rig's network namespaces; tools/demo puts it on a tmpfs.
//   t_s x_m y_m theta_rad pose          line 1: the true pose
//   world REVISION                      then, when the robot's world socket is open: the
//   world obstacle X Y SIDE_M             real world's edits (World::status, one per
//   world vanish X Y                      line), drawn as a separate "world" panel, never
//   world route X Y                       mixed with the planner's model
// The file is replaced by rename, at most every 100 ms and at every hold. A thread of its
// own reads it every 100 ms; the planner's thread only copies the latest offer (a mutex
// held for a copy), so it never waits on the file.
#pragma once

#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace rig::planning {

struct TruthPose {
  double t_s = 0;        // the robot's sim time [s]
  double x_m = 0;        // world frame: X east, Y north [m]; cell (cx, cy) centre at (0.5 cx, -0.5 cy)
  double y_m = 0;
  double theta_rad = 0;  // heading, counter-clockwise from east [rad]
  friend bool operator==(const TruthPose&, const TruthPose&) = default;
};

// One edit of the real world (the grammar of firmware_sim/world.hpp): an obstacle centred
// at fractional cell coordinates, a route cell whose line has vanished, or a route the map
// lacks (x column, y row from the top left, as in the map file).
struct WorldEdit {
  enum class Kind { Obstacle, Vanish, Route };
  Kind kind = Kind::Obstacle;
  double x_cells = 0, y_cells = 0;
  double side_m = 0;  // obstacles only [m]
  friend bool operator==(const WorldEdit&, const WorldEdit&) = default;
};
std::string_view world_edit_kind_name(WorldEdit::Kind kind);

struct WorldOffer {
  std::uint64_t revision = 0;  // the robot's World::revision(): bumps on every change
  std::vector<WorldEdit> edits;
  std::size_t dropped = 0;     // edit lines past kMaxWorldEdits or malformed
  friend bool operator==(const WorldOffer&, const WorldOffer&) = default;
};

struct TruthOffer {
  std::optional<TruthPose> pose;
  std::optional<WorldOffer> world;  // absent: the robot offers no world
  friend bool operator==(const TruthOffer&, const TruthOffer&) = default;
};

// Bounds on what is read (a truth file is not trusted to be small).
constexpr std::size_t kMaxTruthFileBytes = 64 * 1024;
constexpr std::size_t kMaxWorldEdits = 1024;  // more are dropped and counted (WorldOffer::dropped)

// One pose line (or a truth-log line: same first fields); nullopt for a comment or a
// malformed line.
std::optional<TruthPose> parse_truth_line(std::string_view line);
// A whole truth file's text. Malformed world lines are skipped; a file without a world
// revision line offers no world.
TruthOffer parse_truth_text(std::string_view text);
// The offer in a truth file; empty when there is none (not offered yet).
TruthOffer read_truth_file(const std::string& path);

class TruthTail {
 public:
  explicit TruthTail(std::string path);  // the file may not exist yet
  ~TruthTail();
  TruthTail(const TruthTail&) = delete;
  TruthTail& operator=(const TruthTail&) = delete;
  // The latest pose and world, each kept from the last file that had it.
  TruthOffer latest() const;

 private:
  std::string path_;
  mutable std::mutex mutex_;
  TruthOffer latest_;
  std::jthread thread_;
};

}  // namespace rig::planning
