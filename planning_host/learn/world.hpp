// world: the simulated blocks world that knows the true preconditions (the learner
// does not), the world file format, and the Executor seam the learner talks through.
//
// World file (text, one item per line; ';' or '#' starts a comment to end of line):
//   places 1 2 3            the table places, in the order release(~...) tries them
//   (AT B 1) (ON A B)       facts, any number per line: (AT block place), (ON block block),
//   (AT D 2) (ON C D)       (HOLDING block); every block needs exactly one of them
//   require release grounded   an extra true precondition (see below); optional
// Blocks are the names that appear as the block of a fact. Errors name line, column
// and token ("fig4.world:3:9: place '7' is not declared (at '7')").
//
// True preconditions (the physics, in every world):
//   liftup(X)   X is a block, the arm is empty, nothing is on X.
//   release(Y)  the arm holds a block H != Y; nothing is on Y (block) / at Y (place).
//   release(~P ~Q)  goes to the first free place not excluded, else onto the first clear
//               block (world file order) not excluded; fails when there is none.
// Extra true preconditions a world file may add with `require`:
//   release grounded   release(Y) onto a block needs Y to stand on a place (stacks of 2).
// A failed primitive leaves the world unchanged.
#pragma once

#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "planning_host/learn/blocks.hpp"

namespace rig::learn {

struct WorldSpec {
  std::vector<std::string> places;  // declaration order
  std::vector<std::string> blocks;  // first-appearance order
  State initial;
  bool release_grounded = false;  // `require release grounded`
};

// The paper's Fig. 4 with a third, free place for release(~P) (PAPER.md §3.2, Fig. 5).
extern const char* const kFig4WorldText;

// Parses a world file; `file` only names the source in errors.
std::variant<WorldSpec, ParseError> parse_world(std::string_view text, std::string_view file);
// One line of facts, "(AT B 1) (ON A B)", unchecked against any world (line 1 in errors).
std::variant<std::vector<Fact>, ParseError> parse_facts(std::string_view line);
// Reads and parses; an unreadable file is a ParseError with line 0.
std::variant<WorldSpec, ParseError> load_world(const std::string& path);

class BlocksWorld {
 public:
  explicit BlocksWorld(WorldSpec spec);
  // Executes p under the true preconditions; false (and no change) when they do not hold.
  bool execute(const Primitive& p);
  const State& state() const { return state_; }
  const WorldSpec& spec() const { return spec_; }

 private:
  bool is_place(std::string_view n) const;
  bool is_block(std::string_view n) const;
  bool can_release_on(const std::string& held, const std::string& target) const;

  WorldSpec spec_;
  State state_;
};

// The learner's only view of the world: try a primitive, observe the resulting facts.
// The control host can implement this over the link with a simulated arm.
class Executor {
 public:
  virtual ~Executor() = default;
  // True when p succeeded. A failed primitive must leave the world unchanged.
  virtual bool try_primitive(const Primitive& p) = 0;
  // The facts of the world as it is now.
  virtual State observe() = 0;
};

// Executor over an in-process BlocksWorld; counts the primitives tried.
class SimulatedExecutor final : public Executor {
 public:
  explicit SimulatedExecutor(BlocksWorld& world) : world_(world) {}
  bool try_primitive(const Primitive& p) override;
  State observe() override { return world_.state(); }
  int primitives_tried() const { return tried_; }

 private:
  BlocksWorld& world_;
  int tried_ = 0;
};

}  // namespace rig::learn
