// paper_executor: the §3.2 learner's Executor over a PDDL domain — the paper's blocks
// world written as PDDL (domains/paper-blocks.pddl) drives the world the learner acts on.
//
// The learner's primitives map onto the domain's ground actions:
//   liftup(X)       the action named liftup-* with first argument X whose deleted at/on
//                   atoms are all true now (the instance that says where X stands)
//   release(Y)      release-*(H, Y) for the held block H
//   release(~P ~Q)  the first release-*(H, T) the true preconditions allow, trying the
//                   places, then the blocks, in the problem's :objects order, T not excluded
// and each is tried in the world, which applies the domain's true preconditions (a failure
// changes nothing): a simulated world of its own, or the arm over the link.
// observe() shows the (at X P), (on X Y), (holding X) atoms only, upper-cased, in the order
// they became true (the paper's robot sees positions; clear/free/arm-empty are the PDDL
// encoding's bookkeeping), so the paper's trace comes out as with the built-in world.
#pragma once

#include <memory>
#include <string>
#include <variant>

#include "strips/pddl.hpp"
#include "strips/strips.hpp"
#include "planning_host/learn/world.hpp"

namespace rig::learn {

class PaperExecutor final : public Executor {
 public:
  // An error (one line) when the domain lacks the types block/place, the predicates
  // at/on/holding, or liftup-*/release-* actions.
  // `world`: where the ground actions run — another executor over the same domain and
  // problem (e.g. the arm over the CAN link, link_executor.hpp), or nullptr for a
  // simulated true world of its own. A failed ground action must change nothing.
  static std::variant<std::unique_ptr<PaperExecutor>, std::string> make(const pddl::Domain& d,
                                                                        const pddl::Problem& p,
                                                                        strips::ActionExecutor* world = nullptr);
  bool try_primitive(const Primitive& p) override;
  State observe() override { return observed_; }
  int primitives_tried() const { return tried_; }

 private:
  PaperExecutor(const pddl::Domain& d, const pddl::Problem& p, strips::ActionExecutor* world);
  bool run(int g);  // tries g in the world and updates the state and the ordered observation
  std::vector<int> candidates(const std::string& prefix, const std::string& first) const;
  bool deletes_hold(int g) const;
  std::optional<Fact> fact_of(int atom) const;

  strips::Task task_;
  std::unique_ptr<strips::World> own_world_;  // when no world was given
  std::unique_ptr<strips::SimulatedActionExecutor> own_executor_;
  strips::ActionExecutor& world_;
  strips::State state_;  // the world's atoms after the last success
  std::vector<std::string> places_, blocks_;  // :objects order
  State observed_;
  int tried_ = 0;
};

}  // namespace rig::learn
