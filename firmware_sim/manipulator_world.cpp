#include "firmware_sim/manipulator_world.hpp"

#include <cerrno>
#include <cstring>

namespace rig::sim {

ManipulatorWorld::ManipulatorWorld(const pddl::Domain& truth, const pddl::Problem& problem,
                                   const std::string& log_path)
    : task_(truth, problem), world_(task_, truth, task_.make_state(problem.init)) {
  if (log_path.empty()) return;
  log_file_ = std::fopen(log_path.c_str(), "a");
  if (!log_file_) log_error_ = log_path + ": " + std::strerror(errno);
}

ManipulatorWorld::~ManipulatorWorld() {
  if (log_file_) std::fclose(log_file_);
}

control::ArmResult ManipulatorWorld::result(control::ArmStatus status) {
  facts_ = task_.to_string(world_.state());
  return {status, last_applied_, last_, facts_};
}

control::ArmResult ManipulatorWorld::query() { return result(control::ArmStatus::Repeat); }

control::ArmResult ManipulatorWorld::apply(std::uint32_t primitive, std::string_view action) {
  int g = -1;
  if (action != control::kObserveAction) {
    const std::string text(action);
    for (int cand = 0; cand < static_cast<int>(task_.actions().size()) && g < 0; ++cand)
      if (task_.action_name(cand) == text) g = cand;
    if (g < 0) return result(control::ArmStatus::Unknown);
  }
  if (primitive == last_ && last_ != 0) {
    ++repeats_;
    return result(control::ArmStatus::Repeat);
  }
  if (primitive != last_ + 1) {
    ++refused_;
    return result(control::ArmStatus::Refused);
  }
  last_ = primitive;
  last_applied_ = g < 0 || world_.execute(g);
  log_.push_back({primitive, g, last_applied_});
  if (log_file_) {
    std::fprintf(log_file_, "%u %s %.*s\n", primitive, last_applied_ ? "applied" : "refused",
                 static_cast<int>(action.size()), action.data());
    std::fflush(log_file_);  // one line per primitive reaches the kernel before the reply
  }
  return result(control::ArmStatus::Performed);
}

}  // namespace rig::sim
