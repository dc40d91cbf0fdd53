// LinkService: what the control host does between two ticks of its executive — services
// the CAN link, keeps core memory current, and in lockstep holds the robot's clock while
// it waits on the planner. Portable: the Linux control host (serve_command.cpp, over the
// CAN socket's poll loop) and the firmware (control_host/firmware/, over the slcan line)
// run this same code; each brings its LinkDriver.
//
// Real time: the link is serviced for 60% of the last tick cycle (an average), so
// acknowledgements go out promptly and the port's wait sleeps only the rest of the period.
//
// Lockstep: the robot's clock moves only when the executive ticks, so waiting here buys
// nothing but wall time — the old 60% of a cycle that a lockstep cycle is made of grew the
// cycle it was measured on (cycle = work + 0.6 cycle, 2.5 x the work). The link is serviced
// without waiting, except when the executive waits on the link: idle, with nothing in the
// inbox. Then it waits up to kHoldSlice_us for the planner and holds the clock
// (hold_clock()), so no simulated time passes while the planner thinks, a message is
// resent, or the planner restarts: the robot's truth for a seed does not depend on how
// fast the planner and the link answer. Not on a fleet's shared clock
// (PortClient::may_hold_clock): there an idle robot that held the clock would freeze every
// other robot, so an idle robot ticks on, standing still, and its simulated time passes
// with the fleet's. Before it holds the clock it sends the probes that wait for the next
// Step (PortClient::flush): the clock stands still, so they land at the same moment, and
// a host that is then stopped from outside (the firmware's power cut at the end of a run)
// has still closed its last action in the robot's truth log.
//
// No heap; single thread (the control host's loop).
#pragma once

#include <cstdint>

#include "control_host/core_image.hpp"
#include "control_host/executive.hpp"
#include "control_host/link_action_source.hpp"
#include "control_host/port_client.hpp"
#include "util/log_sink.hpp"

namespace rig::control {

// How the link moves on, and on which clock.
class LinkDriver {
 public:
  virtual ~LinkDriver() = default;
  // Takes what arrived (waiting up to max_wait_us for something to), runs the session's
  // timers and sends what is due.
  virtual void step(std::uint64_t max_wait_us) = 0;
  virtual std::uint64_t now_us() = 0;  // [us] the clock the link's timers run on
  virtual bool stop_requested() = 0;   // the host is asked to stop (a signal)
};

class LinkService final : public Executive::BetweenTicks {
 public:
  // [us] longest wall time one held call waits on the link before the executive asks its
  // source again (which repeats an unanswered request on the wall clock, 300 ms and up).
  static constexpr std::uint64_t kHoldSlice_us = 20'000;

  // All must outlive the service; `core` and `log` may be null.
  LinkService(LinkDriver& driver, LinkActionSource& source, const Executive& exec,
              PortClient& port, CoreStore* core, CoreImage& image, util::LogSink* log)
      : driver_(driver), source_(source), exec_(exec), port_(port), core_(core), image_(image), log_(log) {}

  // Time [us] by stage, for the timing line at exit: inside between_ticks (of it blocked
  // in the link driver's step, and of that held for the planner), and outside it (the
  // port's wait and the tick).
  struct Timing {
    std::uint64_t link_us = 0;
    std::uint64_t link_wait_us = 0;
    std::uint64_t held_us = 0;
    std::uint64_t holds = 0;  // between_ticks calls that held the clock
    std::uint64_t outside_us = 0;
    std::uint64_t port_wait_link_us = 0;  // of outside: the link served while the port waited
  };
  const Timing& timing() const { return timing_; }

  bool between_ticks() override;
  bool hold_clock() override { return held_; }

  // While the port waits for the robot (its wait service): the link only, as between ticks
  // in lockstep, without waiting.
  void serve_link_while_port_waits();

 private:
  void step_driver(std::uint64_t max_wait_us);
  void write_core();
  void service_lockstep(std::uint64_t start);
  void service_real_time(std::uint64_t start);
  void log_status(std::uint64_t start);
  bool service(std::uint64_t start);

  LinkDriver& driver_;
  LinkActionSource& source_;
  const Executive& exec_;
  PortClient& port_;
  CoreStore* core_;
  CoreImage& image_;
  util::LogSink* log_;
  std::uint64_t last_us_ = 0, cycle_us_ = 0, last_status_us_ = 0;
  std::uint64_t end_us_ = 0;  // [us] when between_ticks last returned
  std::uint64_t ticks_at_core_write_ = ~0ull;
  bool held_ = false;
  Timing timing_;
};

// After a restart, from `previous` (the image the killed incarnation left): the source
// checks every field first and takes the ids and reports (LinkActionSource::restore); if
// the image is used, the executive resumes its estimate and pose from it, and an action
// that was running is closed in the port's truth log (reported interrupted once the link
// is up). Rejected: nothing is used, the executive keeps its start state.
RestoreResult resume_from_core(const CoreImage& previous, LinkActionSource& source, Executive& exec,
                               HardwarePort& port);

}  // namespace rig::control
