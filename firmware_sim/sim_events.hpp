// Simulator events: world edits and holds keyed to the simulation itself — its clock, the
// robot's true position, or the actions the executive starts — never to the wall clock.
// A test that blocks a cell "when the robot enters (4,9)" therefore has the same outcome
// on a fast, a slow or a loaded machine: the simulator applies the edit in the physics
// step where the condition first holds.
//
// Grammar (one event): WHEN:WHAT
//   WHEN  sim=T          sim time reaches T [s]
//         enter=X,Y      the true pose enters cell (X,Y) for the first time
//         enter=X,Y*N    ... for the N-th time (entries count transitions into the cell;
//                        the cell the robot starts in counts as its first entry)
//         action=N       the executive starts its N-th action (counted in this robot
//                        process, across control-host restarts)
//   WHAT  block:X,Y      put an obstacle on cell (X,Y) (world.hpp `block X Y`)
//         unblock:X,Y    take it away
//         hold:NAME      freeze the simulation at the end of that tick and announce NAME
//                        (the robot process waits for `release NAME` on its world
//                        socket): what the harness does meanwhile — a SIGKILL of a host,
//                        a link partition — happens at a known simulated moment
// Each event fires once. A cell is the one whose centre is nearest the true position
// (cell (cx, cy) is centred at (0.5 cx, -0.5 cy) m).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "hal/camera_geometry.hpp"
#include "firmware_sim/world.hpp"
#include "route/route.hpp"

namespace rig::sim {

struct SimEvent {
  enum class When : std::uint8_t { SimTime, EnterCell, ActionStart };
  enum class What : std::uint8_t { Block, Unblock, Hold };
  When when = When::SimTime;
  double at_s = 0.0;        // SimTime: [s]
  route::Cell cell;         // EnterCell
  int count = 1;            // EnterCell: the N-th entry; ActionStart: the N-th action
  What what = What::Hold;
  route::Cell target;       // Block, Unblock
  std::string hold_name;    // Hold
  std::string text;         // as given, for logs
};

// Parses one event; on error the message names the part that is wrong.
std::variant<SimEvent, std::string> parse_sim_event(std::string_view text);

// The cell whose centre is nearest a world position.
route::Cell cell_at(const camera::Pose2& pose);

// The events of one run, checked by the simulator after every physics step and at every
// action start. Fired world edits are applied at once; fired holds wait in a queue until
// the port takes them (at the end of the tick).
class SimEventSchedule {
 public:
  void add(SimEvent e) { events_.push_back({std::move(e), false}); }
  bool empty() const { return events_.empty(); }

  // After a physics step: the sim time and the true position now.
  void on_step(double t_s, const camera::Pose2& pose, World& world);
  // When the executive starts an action (the port's ActionStarted probe).
  void on_action_started(double t_s, World& world);

  // The oldest fired hold not yet taken, if any.
  std::optional<std::string> take_hold();
  // One line per fired event ("t=12.350 s enter=4,9:block:8,9: ok"), in firing order.
  const std::vector<std::string>& fired_log() const { return fired_log_; }
  bool all_fired() const;

 private:
  struct Entry {
    SimEvent event;
    bool fired;
  };
  void fire(Entry& e, double t_s, World& world);
  std::vector<Entry> events_;
  std::vector<std::string> pending_holds_;
  std::vector<std::string> fired_log_;
  std::optional<route::Cell> last_cell_;
  std::vector<std::pair<route::Cell, int>> entries_;  // entries so far per cell watched
  int actions_started_ = 0;
};

}  // namespace rig::sim
