#include "firmware_sim/truth_file.hpp"

#include <cstdio>

namespace rig::sim {

void TruthFilePublisher::maybe_write(Sim& sim) {
  const auto now = std::chrono::steady_clock::now();
  if (now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  write(sim);
}

void TruthFilePublisher::write(Sim& sim) {
  if (path_.empty()) return;
  const World& world = sim.world();
  if (world.revision() != world_revision_) {
    world_revision_ = world.revision();
    world_lines_ = "world " + std::to_string(world_revision_) + "\n";
    const std::string status = world.status();
    for (std::size_t at = 0; at < status.size();) {
      const std::size_t end = status.find('\n', at);
      world_lines_ += "world " + status.substr(at, end - at) + "\n";
      at = end == std::string::npos ? status.size() : end + 1;
    }
  }
  const auto p = sim.true_pose();
  const std::string tmp = path_ + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  if (!f) return;
  std::fprintf(f, "%.3f %.4f %.4f %.4f pose\n", sim.time_s(), p.x_m, p.y_m, p.theta_rad);
  std::fputs(world_lines_.c_str(), f);
  std::fclose(f);
  std::rename(tmp.c_str(), path_.c_str());
}

}  // namespace rig::sim
