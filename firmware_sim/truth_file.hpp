// TruthFilePublisher: the truth offered live (robot --pose-file) for the operator console —
// the true pose, drawn as "truth", and the real world's edits, drawn as the "world" panel.
// Format (read by planning_host/console/truth_tail.hpp):
//   t_s x_m y_m theta_rad pose      the true pose (the truth log's form)
//   world REVISION                  World::revision()
//   world LINE                      each line of World::status(): obstacle X Y SIDE,
//                                   vanish X Y, route X Y
// A file, replaced by rename (never torn), crosses the rig's network namespaces; tools/demo
// puts it on a tmpfs, so a write costs no shared-filesystem round trips in the VM.
// Written at most every 100 ms of wall time from the robot's serve loop, never from the
// physics; World::status (O(map cells)) only after the world changed.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

#include "firmware_sim/sim.hpp"

namespace rig::sim {

class TruthFilePublisher {
 public:
  explicit TruthFilePublisher(std::string path) : path_(std::move(path)) {}  // "" = off
  void maybe_write(Sim& sim);  // at most every 100 ms of wall time
  void write(Sim& sim);        // at once: a hold freezes the simulation where the file must show it

 private:
  std::string path_;
  std::chrono::steady_clock::time_point last_{};
  std::uint64_t world_revision_ = 0;  // World revisions start at 1
  std::string world_lines_;
};

}  // namespace rig::sim
