// ManipulatorWorld: the arm's true world for learning by experiment (issue 11, PAPER.md
// §3.2): a PDDL domain with its preconditions (strips/) grounded over a problem, driven one
// numbered primitive at a time under the Manipulator contract (hal/manipulator.hpp:
// perform n only when it is the last + 1, answer the last again from memory, refuse the
// rest). Its application log — every primitive performed, once — is the oracle of the
// exactly-once tests; `log_path` also appends each to a file as "n applied|refused ACTION"
// (fsync-free, one write per line: the e2e check reads it after the run).
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "hal/manipulator.hpp"
#include "strips/pddl.hpp"
#include "strips/strips.hpp"

namespace rig::sim {

class ManipulatorWorld final : public control::Manipulator {
 public:
  // Throws std::length_error when the problem has more ground atoms than strips allows.
  ManipulatorWorld(const pddl::Domain& truth, const pddl::Problem& problem, const std::string& log_path = "");
  ~ManipulatorWorld() override;
  ManipulatorWorld(const ManipulatorWorld&) = delete;
  ManipulatorWorld& operator=(const ManipulatorWorld&) = delete;

  control::ArmResult apply(std::uint32_t primitive, std::string_view action) override;
  control::ArmResult query() override;

  struct Performed {
    std::uint32_t primitive;
    int action;  // -1: observe
    bool applied;
  };
  const std::vector<Performed>& application_log() const { return log_; }
  const strips::Task& task() const { return task_; }
  const strips::State& state() const { return world_.state(); }
  int repeats() const { return repeats_; }
  int refused() const { return refused_; }
  // False when --log could not be opened (log_error() says why).
  bool log_ok() const { return log_error_.empty(); }
  const std::string& log_error() const { return log_error_; }

 private:
  control::ArmResult result(control::ArmStatus status);

  strips::Task task_;
  strips::World world_;
  std::uint32_t last_ = 0;
  bool last_applied_ = false;
  std::string facts_;
  std::vector<Performed> log_;
  std::FILE* log_file_ = nullptr;
  std::string log_error_;
  int repeats_ = 0, refused_ = 0;
};

}  // namespace rig::sim
