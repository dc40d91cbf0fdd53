// RemoteManipulator: the arm in another process (firmware_sim's `arm`), reached over
// hal/arm_wire.hpp — the control host's only way to the manipulator world, as
// RemoteHardwarePort is to the robot body. One blocking round trip per call (the arm
// answers at once); a lost connection or a reply of the wrong shape makes it Broken for
// good. Memory: the request and reply live in the object; apply() does not allocate.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "hal/arm_wire.hpp"

namespace rig::control {

class RemoteManipulator final : public Manipulator {
 public:
  // Connects to @rig-arm-NAME, retrying for timeout_ms while no arm listens yet.
  static std::unique_ptr<RemoteManipulator> connect(const std::string& name, int timeout_ms, std::string* error);
  ~RemoteManipulator() override;
  RemoteManipulator(const RemoteManipulator&) = delete;
  RemoteManipulator& operator=(const RemoteManipulator&) = delete;

  ArmResult apply(std::uint32_t primitive, std::string_view action) override;
  ArmResult query() override;
  bool broken() const { return broken_; }

 private:
  explicit RemoteManipulator(int fd) : fd_(fd) {}
  ArmResult call();

  int fd_ = -1;
  bool broken_ = false;
  ArmRequest request_;
  ArmReply reply_;
};

}  // namespace rig::control
