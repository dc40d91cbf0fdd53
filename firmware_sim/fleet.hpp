// FleetSim: several robot bodies in one world (issue 13). Each robot is a Sim of its own
// (body, camera, truth log, events) on a copy of one World; FleetSim keeps the copies
// equal (every world edit goes to all of them) and moves every body on one clock, so the
// truth logs of all robots share their tick times. Before each robot's frame is rendered,
// the other bodies are painted into its world as dark squares of kBodySide_m, the way
// `block` obstacles are, so each camera sees the others as obstacles where they stand at
// that tick. A robot's own body is never painted into its own view.
//
// FleetLockstep serves the bodies to N control hosts (one hardware port each, on its own
// thread, port_server.hpp): the clock advances only when every attached robot's control
// host waits for a later tick, to the earliest time they wait for; a robot without a
// control host (not yet started, or killed) stands still with its wheels off and holds
// nobody up. All port calls are serialised by one mutex.
//
// Holds (sim_events.hpp hold:NAME, each robot's own schedule keyed to its own body): a hold
// that fires in a tick freezes the shared clock for every body at the end of that tick
// until release(NAME); meanwhile control hosts may leave and attach (a kill and restart)
// and every wait for a later tick blocks.
//
// Truth logs: one file per robot (write_fleet_truth_logs), in Sim's format with a header
// line naming the robot, so every reader of one robot's log (read_truth_log,
// check_action_sequence, render_run) reads a fleet robot's log unchanged.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "firmware_sim/sim.hpp"
#include "firmware_sim/world.hpp"
#include "hal/hardware_port.hpp"

namespace rig::sim {

// A robot body's footprint: a square of the wheel base (DriveParams::wheel_base_m) a side.
// Also the "one body length" two bodies must never come closer than (centre to centre).
constexpr double kBodySide_m = 0.30;
// Bodies farther than this from a robot cannot be in its camera's view (which reaches
// under 1 m ahead, hal/camera_geometry.hpp) and are not painted into its world.
constexpr double kBodyViewRange_m = 1.5;

struct FleetRobot {
  std::string name;     // names the robot's port, its truth log, its log lines
  route::State start;
};

class FleetSim {
 public:
  // Copies `world` (its map, look and edits) once per robot. Robot i's noise seed is
  // derived from config.seed and i, so the bodies' noise is independent.
  FleetSim(const World& world, std::span<const FleetRobot> robots, const SimConfig& config);

  std::size_t size() const { return sims_.size(); }
  Sim& sim(std::size_t i) { return *sims_[i]; }
  const Sim& sim(std::size_t i) const { return *sims_[i]; }
  const std::string& name(std::size_t i) const { return names_[i]; }
  double time_s() const { return sims_.front()->time_s(); }

  // One world edit (world.hpp grammar) applied to every robot's world; the result of the
  // first (they are equal copies, so all succeed or all fail alike).
  CommandResult apply(std::string_view command);
  // Moves every body to t_s, paints each robot's neighbours into its world, renders every
  // frame and logs a Tick per robot (no-op for a t_s not ahead).
  void advance_to(double t_s);

 private:
  void paint_neighbours(std::size_t i);
  std::vector<std::unique_ptr<Sim>> sims_;
  std::vector<std::string> names_;
  std::vector<Obstacle> scratch_;  // reused: the bodies painted into one robot's world
};

// Where robot `robot`'s truth log goes for a fleet given `path`: the name goes before
// ".log" (out/truth.log -> out/truth.NAME.log; other paths get ".NAME.log" appended).
std::string fleet_truth_log_path(const std::string& path, std::string_view robot);
// Writes every robot's truth log (fleet_truth_log_path), each headed "# robot NAME".
bool write_fleet_truth_logs(const FleetSim& fleet, const std::string& path, std::string* error);

// The fleet's clock shared by the robots' port-server threads (see the header comment).
class FleetLockstep {
 public:
  explicit FleetLockstep(FleetSim& fleet);
  ~FleetLockstep();
  // Robot i's hardware port (valid for the FleetLockstep's lifetime).
  control::HardwarePort& port(std::size_t i);
  // A control host attached to (true) or left (false) robot i's port; a robot counts in
  // the barrier only while attached.
  void set_attached(std::size_t i, bool attached);
  // Called under the lock when a hold fires: the robot whose schedule held, the hold's
  // name, the sim time the clock is frozen at.
  using HoldHandler = std::function<void(std::size_t robot, const std::string& hold, double t_s)>;
  void set_hold_handler(HoldHandler handler);
  // Lets the clock go on after the hold `name` (`release NAME` on the world socket);
  // refused, saying why, when nothing or another hold is held.
  CommandResult release(std::string_view name);
  // Runs f(fleet) under the lock (world edits from the control socket, truth at exit).
  template <class F>
  auto locked(F&& f) {
    std::lock_guard lock(mutex_);
    return f(fleet_);
  }

 private:
  class Port;
  void wait_until(std::size_t i, double t_s);
  void take_holds();
  FleetSim& fleet_;
  HoldHandler hold_handler_;
  std::vector<std::string> held_;  // fired holds not yet released, oldest first
  std::mutex mutex_;
  std::condition_variable advanced_;
  std::vector<std::unique_ptr<Port>> ports_;
  struct Slot {
    bool attached = false;
    bool waiting = false;
    double target_s = 0.0;
  };
  std::vector<Slot> slots_;
};

// Two bodies' closest approach over their truth logs, compared tick by tick at equal
// times (the fleet's shared clock); ticks present in only one log are skipped.
struct Approach {
  double distance_m = 1e300;  // centre to centre; 1e300 if no common tick
  double t_s = 0.0;           // when
  std::size_t a = 0, b = 0;   // which logs
  std::size_t common_ticks = 0;
};
Approach closest_approach(std::span<const std::vector<TruthEntry>> logs);
// The first common tick at which bodies a and b are closer than `limit_m`, if any.
std::optional<double> first_closer_than(const std::vector<TruthEntry>& a, const std::vector<TruthEntry>& b,
                                        double limit_m);

}  // namespace rig::sim
