#include "control_host/firmware/bench.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <new>

#include "util/text_line.hpp"
#include "link/auth.hpp"
#include "link/siphash.hpp"

namespace rig::firmware {
namespace {

using util::TextLine;

// xorshift32: the noise of one frame, from its seed alone.
struct Noise {
  std::uint32_t s;
  explicit Noise(std::uint32_t seed) : s(seed * 2654435761u + 0x6D2B79F5u) { if (s == 0) s = 1; }
  std::uint32_t next() {
    s ^= s << 13;
    s ^= s >> 17;
    s ^= s << 5;
    return s;
  }
};

// A range of lateral positions [m] along one image row (lo > hi: empty).
struct Span {
  float lo, hi;
  Span meet(Span o) const { return {std::max(lo, o.lo), std::min(hi, o.hi)}; }
};
constexpr Span kAll{-1e30f, 1e30f};
constexpr Span kNone{1.0f, -1.0f};

// Where a + b * lat lies in [lo, hi].
Span linear_span(float a, float b, float lo, float hi) {
  if (std::fabs(b) < 1e-12f) return a >= lo && a <= hi ? kAll : kNone;
  const float l = (lo - a) / b, h = (hi - a) / b;
  return b > 0.0f ? Span{l, h} : Span{h, l};
}

// Fills row[u] = grey for the pixels whose lateral position lies in `span`.
void paint(std::uint8_t* row, int width, float cx, float m_per_px, Span span, std::uint8_t grey) {
  if (span.lo > span.hi) return;
  // lat(u) = (cx - u) * m_per_px falls as u rises.
  const float u_lo = cx - span.hi / m_per_px, u_hi = cx - span.lo / m_per_px;
  const int first = std::max(0, static_cast<int>(std::ceil(std::max(u_lo, -1.0f))));
  const int last = std::min(width - 1, static_cast<int>(std::floor(std::min(u_hi, static_cast<float>(width)))));
  for (int u = first; u <= last; ++u) row[u] = grey;
}

}  // namespace

void CameraRows::build(const camera::CameraGeometry& cam) {
  width = cam.width_px;
  height = std::min(cam.height_px, static_cast<int>(kMaxRows));
  cx = static_cast<float>(cam.cx_px());
  for (int v = 0; v < height; ++v) {
    const camera::RowGround g = camera::row_ground(cam, v);
    const auto i = static_cast<std::size_t>(v);
    valid[i] = g.valid && g.forward_m < 5.0;
    forward_m[i] = static_cast<float>(g.forward_m);
    m_per_px[i] = static_cast<float>(g.lateral_m_per_px);
  }
}

void render_frame(const CameraRows& rows, const camera::Pose2& pose, const Scene& scene,
                  std::uint32_t seed, std::span<std::uint8_t> frame) {
  const int w = rows.width, h = rows.height;
  if (frame.size() < static_cast<std::size_t>(w) * static_cast<std::size_t>(h)) return;
  const float c = static_cast<float>(std::cos(pose.theta_rad));
  const float s = static_cast<float>(std::sin(pose.theta_rad));
  const float hw = scene.line_half_width_m;
  for (int v = 0; v < h; ++v) {
    const auto i = static_cast<std::size_t>(v);
    std::uint8_t* row = frame.data() + i * static_cast<std::size_t>(w);
    std::fill_n(row, w, scene.floor_grey);
    if (!rows.valid[i]) continue;
    // The row's floor points: P(lat) = P0 + lat * (-s, c), lat left positive.
    const float f = rows.forward_m[i], mpp = rows.m_per_px[i];
    const float x0 = static_cast<float>(pose.x_m) + f * c, y0 = static_cast<float>(pose.y_m) + f * s;
    const Span line = linear_span(y0, c, -hw, hw)
                          .meet(linear_span(x0, -s, scene.line_begin_x_m - hw, scene.line_end_x_m + hw));
    paint(row, w, rows.cx, mpp, line, scene.line_grey);
    if (scene.branch) {
      const Span arm = linear_span(x0, -s, scene.branch_x_m - hw, scene.branch_x_m + hw)
                           .meet(linear_span(y0, c, 0.0f, scene.branch_length_m));
      paint(row, w, rows.cx, mpp, arm, scene.line_grey);
    }
    if (scene.obstacle) {
      // |P0 + lat n - O|^2 <= r^2 with |n| = 1: lat^2 + 2 (d.n) lat + |d|^2 - r^2 <= 0.
      const float dx = x0 - scene.obstacle_x_m, dy = y0 - scene.obstacle_y_m;
      const float dn = -dx * s + dy * c;
      const float q = dn * dn - (dx * dx + dy * dy - scene.obstacle_radius_m * scene.obstacle_radius_m);
      if (q >= 0.0f) {
        const float root = std::sqrt(q);
        paint(row, w, rows.cx, mpp, Span{-dn - root, -dn + root}, scene.obstacle_grey);
      }
    }
  }
  // Noise, pixel by pixel in row-major order from the seed.
  Noise noise(seed);
  const auto span = static_cast<std::uint32_t>(2 * scene.noise_grey + 1);
  for (std::size_t k = 0; k < static_cast<std::size_t>(w) * static_cast<std::size_t>(h); ++k) {
    const int grey = frame[k] + static_cast<int>(noise.next() % span) - scene.noise_grey;
    frame[k] = static_cast<std::uint8_t>(std::clamp(grey, 0, 255));
  }
}

std::uint32_t crc32(std::span<const std::uint8_t> bytes) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::uint8_t b : bytes) {
    crc ^= b;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

// ---- BenchPort ------------------------------------------------------------------------

BenchPort::BenchPort(const Scene& scene, const camera::Pose2& start, std::span<std::uint8_t> frame_buffer)
    : scene_(scene), pose_(start), frame_(frame_buffer) {
  rows_.build(body_.camera);
  render_frame(rows_, pose_, scene_, sequence_, frame_);
}

bool BenchPort::read_camera_frame(std::span<std::uint8_t> buffer, control::FrameInfo& info) {
  const std::size_t bytes = static_cast<std::size_t>(body_.camera.width_px) *
                            static_cast<std::size_t>(body_.camera.height_px);
  if (buffer.size() < bytes || frame_.size() < bytes) return false;
  if (buffer.data() != frame_.data()) std::copy_n(frame_.data(), bytes, buffer.data());
  info.width_px = body_.camera.width_px;
  info.height_px = body_.camera.height_px;
  info.sequence = sequence_;
  info.time_us = now_us_;
  return true;
}

control::EncoderCounts BenchPort::read_encoders() {
  control::EncoderCounts e;
  e.left = static_cast<std::int32_t>(std::floor(left_m_ * body_.ticks_per_m));
  e.right = static_cast<std::int32_t>(std::floor(right_m_ * body_.ticks_per_m));
  e.time_us = now_us_;
  return e;
}

void BenchPort::wait_until_us(std::uint64_t t_us) {
  constexpr std::uint64_t kStep_us = 1000;
  constexpr double kDt = 1e-3;
  const double dv = body_.max_wheel_accel_mps2 * kDt;
  bool moved = false;
  while (now_us_ < t_us) {
    const auto toward = [&](double current, double goal) {
      goal = std::clamp(goal, -body_.max_wheel_speed_mps, body_.max_wheel_speed_mps);
      return current + std::clamp(goal - current, -dv, dv);
    };
    left_mps_ = toward(left_mps_, command_.left_mps);
    right_mps_ = toward(right_mps_, command_.right_mps);
    const double dl = left_mps_ * kDt, dr = right_mps_ * kDt;
    left_m_ += dl;
    right_m_ += dr;
    const double ds = 0.5 * (dl + dr), dth = (dr - dl) / body_.wheel_base_m;
    const double mid = pose_.theta_rad + 0.5 * dth;
    pose_.x_m += ds * std::cos(mid);
    pose_.y_m += ds * std::sin(mid);
    pose_.theta_rad += dth;
    now_us_ += kStep_us;
    moved = true;
  }
  if (moved) {
    ++sequence_;
    render_frame(rows_, pose_, scene_, sequence_, frame_);
  }
}

// ---- ListSource -----------------------------------------------------------------------

ListSource::ListSource(std::span<const control::ActionItem> actions) {
  count_ = std::min(actions.size(), kMaxActions);
  std::copy_n(actions.begin(), count_, actions_);
}

std::size_t ListSource::request_actions(std::span<control::ActionItem> out) {
  std::size_t n = 0;
  while (n < out.size() && next_ < count_) out[n++] = actions_[next_++];
  return n;
}

void ListSource::on_action_finished(std::uint16_t id, const route::ExecReport& report) {
  if (done_ < kMaxActions) outcomes_[done_++] = Outcome{id, false, report};
}

void ListSource::on_action_discarded(std::uint16_t id) {
  if (done_ < kMaxActions) outcomes_[done_++] = Outcome{id, true, {}};
}

// ---- the runs -------------------------------------------------------------------------

namespace {

struct VisionCase {
  const char* name;
  Scene scene;
  camera::Pose2 pose;
  std::uint32_t seed;
  float offset_hint_m, heading_hint_rad;
};

constexpr Scene with(Scene s, void (*edit)(Scene&)) {
  edit(s);
  return s;
}

void print_observation(TextLine& t, const control::LineObservation& o) {
  t.key("seen").num(o.line_seen).key("near").num(o.near_line).key("rows").num(o.rows_seen)
      .key("offset").micro(o.offset_m).key("heading").micro(o.heading_rad)
      .key("end").num(o.end_ahead).key("end_fwd").micro(o.end_forward_m)
      .key("branch").num(o.branch_left ? 1 : 0).num(o.branch_right ? 1 : 0).key("branch_fwd").micro(o.branch_forward_m)
      .key("obstacle").num(o.obstacle).key("obstacle_fwd").micro(o.obstacle_forward_m)
      .key("floor").num(o.floor_grey).key("threshold").num(o.line_threshold)
      .key("bits").bits(o.offset_m).str(",").bits(o.heading_rad).str(",").bits(o.end_forward_m)
      .str(",").bits(o.branch_forward_m).str(",").bits(o.obstacle_forward_m);
}

}  // namespace

void run_vision_cases(BenchMemory& memory, LineSink out, Hook between_cases) {
  const control::BodyDescription body{};
  static constexpr Scene plain{};
  // In flash (constexpr), not on the stack.
  static constexpr VisionCase cases[] = {
      {"centred", plain, {0.5, 0.0, 0.0}, 1, 0.0f, 0.0f},
      {"offset-left", plain, {0.5, -0.04, 0.0}, 2, 0.0f, 0.0f},
      {"offset-right-turned", plain, {0.5, 0.03, 0.12}, 3, 0.0f, 0.0f},
      {"heading-left", plain, {0.4, 0.0, -0.25}, 4, 0.0f, 0.0f},
      {"end-ahead", plain, {1.05, 0.0, 0.0}, 5, 0.0f, 0.0f},
      {"branch-left", with(plain, [](Scene& s) { s.branch = true; s.branch_x_m = 0.85f; }),
       {0.5, 0.0, 0.0}, 6, 0.0f, 0.0f},
      {"obstacle", with(plain, [](Scene& s) { s.obstacle = true; s.obstacle_x_m = 0.85f; }),
       {0.5, 0.0, 0.0}, 7, 0.0f, 0.0f},
      {"no-line", with(plain, [](Scene& s) { s.line_begin_x_m = 5.0f; s.line_end_x_m = 6.0f; }),
       {0.5, 0.0, 0.0}, 8, 0.0f, 0.0f},
      {"noisy-hinted", with(plain, [](Scene& s) { s.noise_grey = 25; }), {0.6, 0.02, 0.05}, 9, 0.02f, -0.05f},
  };
  TextLine t;
  if (!memory.vision.configure(body.camera, control::VisionParams{})) {
    out(t.str("VISION configure failed").view());
    return;
  }
  const std::size_t bytes = static_cast<std::size_t>(body.camera.width_px) *
                            static_cast<std::size_t>(body.camera.height_px);
  const auto frame = memory.frame.first(bytes);
  CameraRows rows;
  rows.build(body.camera);
  for (const VisionCase& c : cases) {
    if (between_cases) between_cases();
    render_frame(rows, c.pose, c.scene, c.seed, frame);
    const control::LineObservation o = memory.vision.analyse(frame, c.offset_hint_m, c.heading_hint_rad);
    t.clear();
    t.str("VISION ").str(c.name).key("crc").hex(crc32(frame));
    print_observation(t, o);
    out(t.view());
  }
}

bool run_executive(BenchMemory& memory, ExecutiveBenchStorage& storage, Hook between_ticks,
                   LineSink out, bool print_timing) {
  using route::Action;
  using route::Dir;
  using route::State;
  TextLine t;
  // The route: a line from cell (0,0) to cell (3,0), i.e. X 0 .. 1.5 m; start on (1,0)
  // facing E, 2 cm left of the line and 3 degrees off it.
  const Scene scene{};
  const camera::Pose2 start{0.5, 0.02, 0.05};
  static constexpr control::ActionItem kActions[] = {
      {1, Action::GoAhead, State{1, 0, Dir::E}, State{3, 0, Dir::E}},
      {2, Action::TurnAround, State{3, 0, Dir::E}, State{3, 0, Dir::W}},
      {3, Action::GoAhead, State{3, 0, Dir::W}, State{0, 0, Dir::W}},
  };
  auto& port = *new (storage.port) BenchPort(scene, start, memory.frame);
  auto& source = *new (storage.source) ListSource(kActions);
  auto* exec = new (storage.executive) control::Executive(port, source, memory.frame);
  if (!exec->ready()) {
    out(t.str("EXEC not ready: ").str(exec->config_error()).view());
    return false;
  }
  exec->set_present_state(State{1, 0, Dir::E});
  // Before each tick: the caller's hook, and the previous tick's work into the samples.
  struct Between final : control::Executive::BetweenTicks {
    Hook hook;
    const control::Executive* exec;
    ExecutiveBenchStorage* storage;
    std::uint64_t ticks_seen = 0;  // ticks run() had timed at the last call
    std::size_t samples = 0;
    std::uint64_t unsampled = 0;
    bool between_ticks() override {
      if (hook) hook();
      sample();
      return true;
    }
    void sample() {  // the last tick's work, once per tick
      const std::uint64_t ticks = exec->stats().ticks;
      if (ticks != ticks_seen) {
        ticks_seen = ticks;
        const std::uint64_t w = exec->last_tick_work_us();
        if (samples < ExecutiveBenchStorage::kTimedTicks) {
          storage->tick_work_us[samples++] = static_cast<std::uint16_t>(w > 0xFFFF ? 0xFFFF : w);
        } else {
          ++unsampled;
        }
      }
    }
  } between;
  between.hook = between_ticks;
  between.exec = exec;
  between.storage = &storage;
  constexpr std::uint64_t kMaxTicks = 2000;  // 100 s of robot time at 20 Hz
  const std::uint64_t ticks = exec->run(kMaxTicks, &between);
  between.sample();  // run() ends after a tick, without a call of the hook
  bool all_ok = exec->finished();
  for (const ListSource::Outcome& o : source.outcomes()) {
    const route::ExecReport& r = o.report;
    all_ok = all_ok && !o.discarded && r.ok;
    t.clear();
    t.str("ACTION").key("id").num(o.id).key("discarded").num(o.discarded).key("ok").num(r.ok)
        .key("reason").num(static_cast<int>(r.reason)).key("dp").num(r.last_decision_point.x).str(",")
        .num(r.last_decision_point.y).key("heading").str(std::string_view(&"NESW"[static_cast<int>(r.heading)], 1))
        .key("distance").micro(r.distance_since_dp_m).key("trusted").num(r.position_trusted);
    out(t.view());
  }
  const control::ExecutiveStats& s = exec->stats();
  t.clear();
  t.str("EXEC").key("ticks").unum(ticks).key("decision_points").unum(s.decision_points)
      .key("ok").unum(s.actions_ok).key("failed").unum(s.actions_failed)
      .key("frames_missing").unum(s.frames_missing)
      .key("pose").micro(port.pose().x_m).str(",").micro(port.pose().y_m).str(",").micro(port.pose().theta_rad);
  out(t.view());
  if (print_timing) {
    // The deadline monitor on this target's clock: not compared between targets.
    t.clear();
    std::uint16_t* first = storage.tick_work_us;
    std::uint16_t* middle = first + between.samples / 2;
    std::nth_element(first, middle, first + between.samples);  // in place: no allocation
    t.str("TIMING").key("ticks").unum(s.ticks).key("overruns").unum(s.overruns)
        .key("max_work_us").unum(s.max_work_us)
        .key("mean_work_us").unum(s.ticks ? s.total_work_us / s.ticks : 0)
        .key("median_work_us").unum(between.samples ? *middle : 0)
        .key("sampled").unum(between.samples).key("unsampled").unum(between.unsampled);
    out(t.view());
  }
  exec->~Executive();
  source.~ListSource();
  port.~BenchPort();
  return all_ok;
}

void run_siphash_check(LineSink out) {
  std::uint8_t key[link::kSipHashKeyBytes];
  std::uint8_t msg[64];
  for (std::size_t i = 0; i < sizeof key; ++i) key[i] = static_cast<std::uint8_t>(i);
  for (std::size_t i = 0; i < 15; ++i) msg[i] = static_cast<std::uint8_t>(i);
  TextLine t;
  const auto bytes = [&t](const std::array<std::uint8_t, link::kSipHashTagBytes>& tag) {
    static constexpr char kHex[] = "0123456789abcdef";
    for (std::uint8_t b : tag) t.str(std::string_view(&kHex[b >> 4], 1)).str(std::string_view(&kHex[b & 15], 1));
  };
  t.str("SIPHASH").key("paper");
  bytes(link::siphash24(std::span(msg, 15), key));
  Noise noise(27);
  for (auto& k : key) k = static_cast<std::uint8_t>(noise.next());
  for (auto& m : msg) m = static_cast<std::uint8_t>(noise.next());
  t.key("seeded");
  bytes(link::siphash24(msg, key));
  // An Auth frame's MAC (PROTOCOL.md §11.2) of a seeded classic frame.
  link::AuthKey auth_key;
  for (auto& k : auth_key.bytes) k = static_cast<std::uint8_t>(noise.next());
  link::CanFrame frame;
  frame.id = 0x123;
  frame.len = 8;
  for (std::size_t i = 0; i < 8; ++i) frame.data[i] = static_cast<std::uint8_t>(noise.next());
  t.key("frame_mac");
  for (std::uint8_t b : link::frame_mac(auth_key, frame, 7, 9, 0x0102030405060708ull))
    t.str(std::string_view(&"0123456789abcdef"[b >> 4], 1)).str(std::string_view(&"0123456789abcdef"[b & 15], 1));
  out(t.view());
}

}  // namespace rig::firmware
