#include "firmware_sim/sim.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

namespace rig::sim {
namespace {

std::uint64_t elapsed_us(std::chrono::steady_clock::time_point since) {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
      std::chrono::steady_clock::now() - since).count());
}

std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t salt) {
  // splitmix64: decorrelates the odometry and camera streams drawn from one seed.
  std::uint64_t z = seed + salt * 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

camera::CameraConfig seeded_camera(camera::CameraConfig c, std::uint64_t seed) {
  c.seed = derive_seed(seed, 2);
  return c;
}

}  // namespace

Sim::Sim(World world, const SimConfig& config)
    : config_(config), world_(std::move(world)),
      drive_(config.drive, derive_seed(config.seed, 1)),
      camera_(seeded_camera(config.camera, config.seed)),
      frame_(camera_.frame_bytes(), 0) {
  truth_.reserve(4096);
  render();
}

void Sim::place_robot(route::State s) { place_robot(world_pose(s)); }

void Sim::place_robot(const camera::Pose2& pose) {
  drive_.set_pose(Eigen::Vector3d(pose.x_m, pose.y_m, pose.theta_rad));
  pose_exposure_start_ = pose;
  render();
}

camera::Pose2 Sim::true_pose() const {
  const Eigen::Vector3d& p = drive_.pose();
  return {p.x(), p.y(), p.z()};
}

void Sim::advance_to(double t_s) {
  step_to(t_s);
  finish_tick();
}

void Sim::step_to(double t_s) {
  const double dt = config_.physics_step_s;
  const double exposure = config_.camera.exposure_s;
  bool exposure_marked = exposure <= 0.0;
  const auto physics_start = std::chrono::steady_clock::now();
  ++timing_.advances;
  while (time_s_ + 0.5 * dt < t_s) {
    if (control_) control_->poll(world_);
    if (!exposure_marked && time_s_ + 0.5 * dt >= t_s - exposure) {
      pose_exposure_start_ = true_pose();
      exposure_marked = true;
    }
    drive_.step(dt);
    time_s_ += dt;
    events_.on_step(time_s_, true_pose(), world_);
  }
  if (control_) control_->poll(world_);
  if (!exposure_marked) pose_exposure_start_ = true_pose();
  time_s_ = std::max(time_s_, t_s);
  timing_.physics_us += elapsed_us(physics_start);
}

void Sim::finish_tick() {
  const auto render_start = std::chrono::steady_clock::now();
  render();
  timing_.render_us += elapsed_us(render_start);
  truth_.push_back({TruthEntry::Kind::Tick, time_s_, true_pose(), 0, route::Action::Stop, true});
  if (truth_.capacity() - truth_.size() < kProbeHeadroom) truth_.reserve(2 * truth_.capacity());
}

void Sim::render() {
  camera_.render(world_.floor(), true_pose(), pose_exposure_start_, frame_seq_, frame_);
  ++frame_seq_;
  if (!frame_dir_.empty() && frame_error_.empty()) {
    char name[32];
    std::snprintf(name, sizeof name, "/frame_%06u.png", frame_seq_);
    camera::save_png(frame_dir_ + name, frame_, config_.camera.geometry.width_px,
                     config_.camera.geometry.height_px, &frame_error_);
  }
}

void Sim::log_action(TruthEntry::Kind kind, std::uint16_t id, route::Action a, bool ok) {
  if (kind == TruthEntry::Kind::ActionStarted) events_.on_action_started(time_s_, world_);
  if (truth_.size() < truth_.capacity())
    truth_.push_back({kind, time_s_, true_pose(), id, a, ok});
  else
    ++dropped_events_;
}

bool Sim::write_truth_log(const std::string& path, std::string* error, std::string_view robot_name) const {
  std::ofstream out(path);
  if (!out) {
    if (error) *error = path + ": cannot write truth log";
    return false;
  }
  out << "# truth log: t_s x_m y_m theta_rad event [action_id action ok]\n"
         "# world frame: X east, Y north; cell (cx, cy) centre at (0.5 cx, -0.5 cy)\n";
  if (!robot_name.empty()) out << "# robot " << robot_name << "\n";
  if (dropped_events_ > 0) out << "# WARNING: " << dropped_events_ << " action events dropped\n";
  char line[160];
  for (const TruthEntry& e : truth_) {
    const char* kind = e.kind == TruthEntry::Kind::Tick ? "tick"
                       : e.kind == TruthEntry::Kind::ActionStarted ? "start" : "end";
    int n = std::snprintf(line, sizeof line, "%.3f %.4f %.4f %.4f %s", e.t_s, e.pose.x_m,
                          e.pose.y_m, e.pose.theta_rad, kind);
    if (e.kind != TruthEntry::Kind::Tick)
      std::snprintf(line + n, sizeof line - static_cast<std::size_t>(n), " %u %s %s",
                    static_cast<unsigned>(e.action_id),
                    std::string(route::action_name(e.action)).c_str(), e.ok ? "ok" : "failed");
    out << line << '\n';
  }
  if (!out) {
    if (error) *error = path + ": write failed";
    return false;
  }
  return true;
}

std::optional<std::vector<TruthEntry>> read_truth_log(const std::string& path, std::string* error) {
  std::ifstream in(path);
  if (!in) {
    if (error) *error = path + ": cannot open truth log";
    return std::nullopt;
  }
  std::vector<TruthEntry> log;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    TruthEntry e;
    std::string kind;
    if (!(s >> e.t_s >> e.pose.x_m >> e.pose.y_m >> e.pose.theta_rad >> kind)) kind.clear();
    bool ok = kind == "tick";
    if (kind == "start" || kind == "end") {
      unsigned id = 0;
      std::string action, verdict;
      const auto a = (s >> id >> action >> verdict) ? route::parse_action(action) : std::nullopt;
      ok = a && id <= 0xFFFF && (verdict == "ok" || verdict == "failed");
      if (ok) {
        e.kind = kind == "start" ? TruthEntry::Kind::ActionStarted : TruthEntry::Kind::ActionEnded;
        e.action_id = static_cast<std::uint16_t>(id);
        e.action = *a;
        e.ok = verdict == "ok";
      }
    }
    if (!ok) {
      if (error) *error = path + ":" + std::to_string(line_no) + ": not a truth log line";
      return std::nullopt;
    }
    log.push_back(e);
  }
  return log;
}

std::string check_action_sequence(const std::vector<TruthEntry>& log,
                                  std::span<const std::uint16_t> expected_ids) {
  std::size_t next = 0;
  bool running = false;
  std::uint16_t current = 0;
  for (const TruthEntry& e : log) {
    if (e.kind == TruthEntry::Kind::Tick) continue;  // (a dropped event shows as a break)
    const std::string id = std::to_string(e.action_id);
    if (e.kind == TruthEntry::Kind::ActionStarted) {
      if (running) return "action " + id + " started while " + std::to_string(current) + " ran";
      if (next >= expected_ids.size()) return "action " + id + " started after the last expected one";
      if (e.action_id != expected_ids[next])
        return "action " + id + " started, expected " + std::to_string(expected_ids[next]) +
               (e.action_id < expected_ids[next] ? " (executed twice?)" : " (one skipped?)");
      running = true;
      current = e.action_id;
    } else {
      if (!running || e.action_id != current) return "action " + id + " ended without starting";
      running = false;
      ++next;
    }
  }
  if (running) return "action " + std::to_string(current) + " never ended";
  if (next != expected_ids.size())
    return "only " + std::to_string(next) + " of " + std::to_string(expected_ids.size()) +
           " actions ran";
  return "";
}

SimHardwarePort::SimHardwarePort(Sim& sim, double time_scale)
    : sim_(sim), time_scale_(time_scale), wall_start_(std::chrono::steady_clock::now()),
      sim_start_s_(sim.time_s()) {}

control::BodyDescription SimHardwarePort::describe() const {
  const DriveParams& d = sim_.config().drive;
  control::BodyDescription b;
  b.wheel_base_m = d.wheel_base_m;
  b.ticks_per_m = d.ticks_per_m();
  b.max_wheel_speed_mps = d.max_wheel_speed_mps;
  b.max_wheel_accel_mps2 = d.max_wheel_accel_mps2;
  b.camera = sim_.camera_geometry();
  return b;
}

bool SimHardwarePort::read_camera_frame(std::span<std::uint8_t> buffer, control::FrameInfo& info) {
  const auto frame = sim_.frame();
  if (buffer.size() < frame.size() || frame.empty()) return false;
  std::memcpy(buffer.data(), frame.data(), frame.size());
  info.width_px = sim_.camera_geometry().width_px;
  info.height_px = sim_.camera_geometry().height_px;
  info.sequence = sim_.frame_sequence();
  info.time_us = static_cast<std::uint64_t>(std::llround(sim_.time_s() * 1e6));
  return true;
}

control::EncoderCounts SimHardwarePort::read_encoders() {
  return {sim_.drive().encoder_left(), sim_.drive().encoder_right(),
          static_cast<std::uint64_t>(std::llround(sim_.time_s() * 1e6))};
}

void SimHardwarePort::set_wheel_command(const control::WheelCommand& command) {
  sim_.set_wheel_command(command.left_mps, command.right_mps);
}

std::uint64_t SimHardwarePort::now_us() {
  if (time_scale_ <= 0.0) return static_cast<std::uint64_t>(std::llround(sim_.time_s() * 1e6));
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count();
  return static_cast<std::uint64_t>(std::llround((sim_start_s_ + wall_s * time_scale_) * 1e6));
}

void SimHardwarePort::wait_until_us(std::uint64_t t_us) {
  const double t_s = static_cast<double>(t_us) * 1e-6;
  if (time_scale_ > 0.0) {
    const auto wall = wall_start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                        std::chrono::duration<double>((t_s - sim_start_s_) / time_scale_));
    std::this_thread::sleep_until(wall);
  }
  sim_.advance_to(t_s);
  while (auto hold = sim_.events().take_hold())
    if (hold_handler_) hold_handler_(*hold);
}

void SimHardwarePort::probe(control::ProbeEvent event, std::uint16_t action_id,
                            route::Action action, bool ok) {
  sim_.log_action(event == control::ProbeEvent::ActionStarted ? TruthEntry::Kind::ActionStarted
                                                              : TruthEntry::Kind::ActionEnded,
                  action_id, action, ok);
}

}  // namespace rig::sim
