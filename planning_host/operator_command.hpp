// Operator commands of the live console and `tools/operator` (PAPER.md §2.1, §2.3: the
// operator watches and intervenes while the robot drives). One line of text each:
//   status                  the planner's present state (changes nothing)
//   pause | resume          stop / restart handing actions to the control host (the
//                           robot finishes what it holds, then waits)
//   block X,Y | unblock X,Y a cell impassable / passable in the PLANNER's model
//   goal X,Y,D              a new goal: re-plan from where the robot is
//   criterion NAME          the evaluation criterion (manhattan, euclidean, fewest-turns)
//   rule remove NAME        take a standard rule out of the rule book
//   rule restore NAME       put it back
//   cancel                  retract every handed action the robot has not started
//   mode full|stream        plan the whole route first, or execute before planning ends
//   answer N CHOICE         answer question N (only while one is open)
//   quit                    end an interactive run (serve --interactive), at the goal or
//                           not; the robot stops where it is
// For a fleet (planning_host fleet-serve) a command names its robot first: `NAME: pause`
// (also `NAME:pause`). `block`/`unblock` and `status` may go without a name (the planner's
// model is the fleet's); FleetServer::operate refuses the others without one, naming the
// robots. `planning_host serve` (one robot) refuses a named command.
// Parsing happens where the text arrives (the console's HTTP threads): text that does not
// parse never reaches the planner. The planner side (PlannerLinkServer::operate) decides
// whether a parsed command can be done now and answers accepted or refused-with-reason.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <variant>

#include "route/route.hpp"

namespace rig::planning {

enum class OperatorVerb : std::uint8_t {
  Status, Pause, Resume, Block, Unblock, Goal, Criterion, RuleRemove, RuleRestore, Cancel, Mode, Answer, Quit,
};

struct OperatorCommand {
  OperatorVerb verb = OperatorVerb::Status;
  route::Cell cell{};         // Block, Unblock
  route::State goal{};        // Goal
  std::string name;           // Criterion, RuleRemove, RuleRestore, Mode (full|stream), Answer's choice
  std::uint32_t question = 0; // Answer
  std::string robot;          // the robot it is for ("NAME: ..."), empty: unnamed
  friend bool operator==(const OperatorCommand&, const OperatorCommand&) = default;
};

// Longest command line accepted (bytes); longer input is refused before it is parsed.
constexpr std::size_t kMaxOperatorCommandBytes = 200;

// The command, or an error naming what is wrong and where ("block 9: 'X,Y' expected, got '9'";
// "robot a: pause: takes no arguments, got 'x'").
std::variant<OperatorCommand, std::string> parse_operator_command(std::string_view text);
// The canonical text (parse_operator_command(to_text(c)) == c); the journal stores it.
std::string to_text(const OperatorCommand& c);
// Everything but `status` changes the plan or its execution (and needs the console token).
bool changes_plan(OperatorVerb v);
// The one-line usage of every command, for --help and error messages.
std::string_view operator_command_usage();

}  // namespace rig::planning
