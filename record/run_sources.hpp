// run_sources: a finished tools/demo run's artefacts as run.mcap needs them, and the one
// clock they are put on.
//
// The clock is the bus's: candump's CLOCK_REALTIME stamps [ns since epoch]. The robot's
// truth log counts simulated seconds (in lockstep they do not keep pace with the wall), so
// it is mapped onto the bus through anchors: the end of action k in the truth log is the
// moment the first ExecReport of action k (of that robot's node) is on the bus; between
// anchors the map is linear, before the first and after the last it goes on at the rate of
// the nearest two (held within the bus's first and last frame).
// The planner's trace has no clock: an `exec` event takes the time of its ExecReport
// frame, a `transfer` that of its first ActionAssign frame (by the wire's id: the trace's
// plus kFailureIdGap per failed report before it), and every other event the time of the
// event before it (so the trace keeps its order).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "firmware_sim/sim.hpp"
#include "link/can_frame.hpp"
#include "link/candump_log.hpp"

namespace rig::record {

struct CanLine {
  std::uint64_t t_ns = 0;           // [ns since epoch] the frame's bus timestamp
  std::string interface;
  link::CanFrame frame;
  link::FrameDirection direction = link::FrameDirection::Unknown;
};

struct RobotTruth {
  std::string name;                       // "rig" for the one-robot demo
  std::uint8_t node = 1;                  // its control host's node number on the bus
  std::vector<sim::TruthEntry> entries;
};

// Maps simulated seconds to bus time [ns] (the header's rule).
class SimClock {
 public:
  // Anchors come in increasing sim and bus time.
  void add_anchor(double sim_s, std::uint64_t bus_ns) { anchors_.push_back({sim_s, bus_ns}); }
  // The bus's first and last frame: with no anchor sim time 0 is the first, one second a
  // second; with anchors no time maps outside.
  void set_bus_span(std::uint64_t first_ns, std::uint64_t last_ns) { first_ns_ = first_ns; last_ns_ = last_ns; }
  std::uint64_t to_bus_ns(double sim_s) const;
  std::size_t anchors() const { return anchors_.size(); }
  double last_sim_s() const { return anchors_.back().sim_s; }

 private:
  struct Anchor { double sim_s; std::uint64_t bus_ns; };
  std::vector<Anchor> anchors_;  // in sim order
  std::uint64_t first_ns_ = 0, last_ns_ = 0;
};

// A log line of the run's own (operator.log, events.log) with its time.
struct TextLine {
  std::uint64_t t_ns = 0;
  std::string source, text;
};

// Every reader below: nullopt and *error = "FILE:LINE: what" on bad input.
std::optional<std::vector<CanLine>> read_can_lines(const std::string& path, std::string* error);
// The anchors of one robot's truth log on the bus (action ends to their ExecReports).
SimClock align_truth(const RobotTruth& robot, const std::vector<CanLine>& can);
// trace.json with each event's bus time (the header's rule) as "t_ns".
std::optional<nlohmann::ordered_json> read_trace(const std::string& path, const std::vector<CanLine>& can,
                                         std::string* error);
// operator.log ("sent|answer|question EPOCH_S ...") as lines; a missing file is none.
std::optional<std::vector<TextLine>> read_operator_log(const std::string& path, std::string* error);

}  // namespace rig::record
