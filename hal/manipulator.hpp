// Manipulator: the arm the control host may drive in a learning run (issue 11, PAPER.md
// §3.2), as HardwarePort is the wheels and the camera. The control host knows no domain:
// it passes a ground action as text ("(pick ball1 rooma left)") and gets back whether the
// arm could do it and the facts the arm's sensors see afterwards.
//
// Exactly once, at the arm (the last line of defence, below the control host's own
// ExperimentServer): primitives are numbered 1, 2, ...; the arm performs number n only when
// n is its last + 1, answers its last number again from memory without moving (a control
// host killed after the arm acted and before it could note that asks again), and refuses
// anything else. The text "observe" performs nothing but takes a number.
//
// Implementations: firmware_sim's ManipulatorWorld (the true PDDL domain, in the arm
// process or in-process in tests) and control_host's RemoteManipulator (over arm_wire).
// apply() must not allocate: the facts land in the implementation's fixed buffer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace rig::control {

// [bytes] the longest facts text an arm reports (a LearnReport carries at most
// link::kMaxLearnFactsText of it; the server refuses to send a longer one, naming it).
constexpr std::size_t kMaxArmFactsText = 4096;
constexpr std::size_t kMaxArmActionText = 255;
inline constexpr std::string_view kObserveAction = "observe";

enum class ArmStatus : std::uint8_t {
  Performed = 0,  // n was the next number: the arm tried it (applied says whether it could)
  Repeat = 1,     // n was the last number: answered from memory, nothing moved
  Refused = 2,    // n is neither: nothing moved
  Unknown = 3,    // the text names no action of the arm's world: nothing moved, no number taken
  Broken = 4,     // the arm cannot be reached
};

struct ArmResult {
  ArmStatus status = ArmStatus::Broken;
  bool applied = false;           // Performed/Repeat: the true precondition held
  std::uint32_t last = 0;         // the arm's last number after the call
  std::string_view facts;         // every true atom, space-separated; valid until the next call
};

class Manipulator {
 public:
  virtual ~Manipulator() = default;
  virtual ArmResult apply(std::uint32_t primitive, std::string_view action) = 0;
  // The arm's last number and the facts now, without moving (status Repeat, or Broken).
  virtual ArmResult query() = 0;
};

}  // namespace rig::control
