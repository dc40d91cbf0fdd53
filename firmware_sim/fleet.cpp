#include "firmware_sim/fleet.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace rig::sim {
namespace {

World copy_world(const World& w) {
  World copy(w.model_map(), w.look());
  // status() lists every edit in the command grammar, so replaying it rebuilds the truth.
  copy.apply_overlay(w.status(), "fleet world copy");
  return copy;
}

double distance_m(const camera::Pose2& a, const camera::Pose2& b) {
  return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m);
}

// Tick entries by time in milliseconds (the log's precision), for matching across logs.
std::map<long long, camera::Pose2> ticks_by_ms(const std::vector<TruthEntry>& log) {
  std::map<long long, camera::Pose2> out;
  for (const TruthEntry& e : log)
    if (e.kind == TruthEntry::Kind::Tick) out[std::llround(e.t_s * 1000.0)] = e.pose;
  return out;
}

}  // namespace

FleetSim::FleetSim(const World& world, std::span<const FleetRobot> robots, const SimConfig& config) {
  for (std::size_t i = 0; i < robots.size(); ++i) {
    SimConfig c = config;
    c.seed = config.seed + 1000 * i;  // Sim decorrelates its streams from the seed
    sims_.push_back(std::make_unique<Sim>(copy_world(world), c));
    sims_.back()->place_robot(robots[i].start);
    names_.push_back(robots[i].name);
  }
  scratch_.reserve(robots.size());
  for (std::size_t i = 0; i < size(); ++i) paint_neighbours(i);
  for (auto& s : sims_) s->place_robot(s->true_pose());  // re-renders with the neighbours
}

CommandResult FleetSim::apply(std::string_view command) {
  CommandResult first;
  for (std::size_t i = 0; i < size(); ++i) {
    CommandResult r = sims_[i]->world().apply(command);
    if (i == 0) first = std::move(r);
  }
  return first;
}

void FleetSim::paint_neighbours(std::size_t i) {
  scratch_.clear();
  const camera::Pose2 me = sims_[i]->true_pose();
  for (std::size_t j = 0; j < size(); ++j) {
    if (j == i) continue;
    const camera::Pose2 other = sims_[j]->true_pose();
    if (distance_m(me, other) > kBodyViewRange_m) continue;
    scratch_.push_back({other.x_m / route::kCellPitch_m, -other.y_m / route::kCellPitch_m, kBodySide_m});
  }
  sims_[i]->world().set_bodies(scratch_);
}

void FleetSim::advance_to(double t_s) {
  if (t_s <= time_s()) return;
  for (auto& s : sims_) s->step_to(t_s);
  for (std::size_t i = 0; i < size(); ++i) {
    paint_neighbours(i);
    sims_[i]->finish_tick();
  }
}

std::string fleet_truth_log_path(const std::string& path, std::string_view robot) {
  const bool dot_log = path.size() > 4 && path.ends_with(".log");
  return (dot_log ? path.substr(0, path.size() - 4) : path) + "." + std::string(robot) + ".log";
}

bool write_fleet_truth_logs(const FleetSim& fleet, const std::string& path, std::string* error) {
  for (std::size_t i = 0; i < fleet.size(); ++i)
    if (!fleet.sim(i).write_truth_log(fleet_truth_log_path(path, fleet.name(i)), error, fleet.name(i)))
      return false;
  return true;
}

// One robot's hardware port: SimHardwarePort on its body, every call under the fleet's
// lock, and the wait for the next tick going through the shared clock.
class FleetLockstep::Port final : public control::HardwarePort {
 public:
  Port(FleetLockstep& owner, std::size_t index)
      : owner_(owner), index_(index), inner_(owner.fleet_.sim(index), 0.0) {}
  control::BodyDescription describe() const override { return inner_.describe(); }
  bool read_camera_frame(std::span<std::uint8_t> buffer, control::FrameInfo& info) override {
    std::lock_guard lock(owner_.mutex_);
    return inner_.read_camera_frame(buffer, info);
  }
  control::EncoderCounts read_encoders() override {
    std::lock_guard lock(owner_.mutex_);
    return inner_.read_encoders();
  }
  void set_wheel_command(const control::WheelCommand& command) override {
    std::lock_guard lock(owner_.mutex_);
    inner_.set_wheel_command(command);
  }
  std::uint64_t now_us() override {
    std::lock_guard lock(owner_.mutex_);
    return inner_.now_us();
  }
  void wait_until_us(std::uint64_t t_us) override { owner_.wait_until(index_, static_cast<double>(t_us) * 1e-6); }
  void probe(control::ProbeEvent event, std::uint16_t action_id, route::Action action, bool ok) override {
    std::lock_guard lock(owner_.mutex_);
    inner_.probe(event, action_id, action, ok);
  }

 private:
  FleetLockstep& owner_;
  std::size_t index_;
  SimHardwarePort inner_;
};

FleetLockstep::FleetLockstep(FleetSim& fleet) : fleet_(fleet), slots_(fleet.size()) {
  for (std::size_t i = 0; i < fleet.size(); ++i) ports_.push_back(std::make_unique<Port>(*this, i));
}

FleetLockstep::~FleetLockstep() = default;

control::HardwarePort& FleetLockstep::port(std::size_t i) { return *ports_[i]; }

void FleetLockstep::set_attached(std::size_t i, bool attached) {
  std::lock_guard lock(mutex_);
  slots_[i].attached = attached;
  slots_[i].waiting = false;
  advanced_.notify_all();  // a robot leaving may be the one the others waited for
}

void FleetLockstep::set_hold_handler(HoldHandler handler) {
  std::lock_guard lock(mutex_);
  hold_handler_ = std::move(handler);
}

CommandResult FleetLockstep::release(std::string_view name) {
  std::lock_guard lock(mutex_);
  if (held_.empty()) return {false, "nothing is held"};
  if (name != held_.front()) return {false, "the hold is '" + held_.front() + "'"};
  held_.erase(held_.begin());
  advanced_.notify_all();
  return {true, ""};
}

void FleetLockstep::take_holds() {
  for (std::size_t i = 0; i < fleet_.size(); ++i)
    while (auto hold = fleet_.sim(i).events().take_hold()) {
      if (hold_handler_) hold_handler_(i, *hold, fleet_.time_s());
      held_.push_back(std::move(*hold));
    }
}

void FleetLockstep::wait_until(std::size_t i, double t_s) {
  std::unique_lock lock(mutex_);
  // Sim times are multiples of the physics step; half a step of slack absorbs rounding.
  const double slack_s = 0.5 * fleet_.sim(0).config().physics_step_s;
  if (!slots_[i].attached) return;  // an idle port's clock: the others move the world
  slots_[i].waiting = true;
  slots_[i].target_s = t_s;
  while (slots_[i].attached && fleet_.time_s() + slack_s < t_s) {
    double earliest = t_s;
    bool all_waiting = true;
    for (const Slot& s : slots_) {
      if (!s.attached) continue;
      // Waiting for a time already reached is as good as busy: it has yet to wake, and
      // will come back with its next tick, which the clock must not run past.
      const bool blocked = s.waiting && fleet_.time_s() + slack_s < s.target_s;
      all_waiting = all_waiting && blocked;
      if (blocked) earliest = std::min(earliest, s.target_s);
    }
    if (all_waiting && held_.empty()) {
      fleet_.advance_to(earliest);
      take_holds();
      advanced_.notify_all();
    } else {
      advanced_.wait(lock);
    }
  }
  slots_[i].waiting = false;
}

Approach closest_approach(std::span<const std::vector<TruthEntry>> logs) {
  Approach best;
  std::vector<std::map<long long, camera::Pose2>> ticks;
  for (const auto& log : logs) ticks.push_back(ticks_by_ms(log));
  for (std::size_t a = 0; a < ticks.size(); ++a)
    for (std::size_t b = a + 1; b < ticks.size(); ++b)
      for (const auto& [ms, pose] : ticks[a]) {
        const auto other = ticks[b].find(ms);
        if (other == ticks[b].end()) continue;
        ++best.common_ticks;
        const double d = distance_m(pose, other->second);
        if (d < best.distance_m) best = {d, static_cast<double>(ms) * 1e-3, a, b, best.common_ticks};
      }
  return best;
}

std::optional<double> first_closer_than(const std::vector<TruthEntry>& a, const std::vector<TruthEntry>& b,
                                        double limit_m) {
  const auto tb = ticks_by_ms(b);
  for (const auto& [ms, pose] : ticks_by_ms(a)) {
    const auto other = tb.find(ms);
    if (other != tb.end() && distance_m(pose, other->second) < limit_m) return static_cast<double>(ms) * 1e-3;
  }
  return std::nullopt;
}

}  // namespace rig::sim
