// control_host_bench: frames rendered and processed per second at 64x48 and 160x120, and
// the executive's CPU time per tick (median, p99) beside the tick budget. Lockstep runs of
// the §3.1 sequence on etl1975, repeated until enough ticks are collected. Not a test.
//
//   control_host_bench [--out FILE] [--ticks N]
// Writes the table to FILE (default control_host_bench.txt) and to stdout.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "camera_emu/camera_emu.hpp"
#include "control_host/executive.hpp"
#include "control_host/offline_action_source.hpp"
#include "firmware_sim/sim.hpp"
#include "route/route_map.hpp"
#include "util/cli.hpp"

namespace {

using namespace rig;

double thread_cpu_us() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}

double wall_us() {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5));
  return v[i];
}

struct Result {
  int width = 0, height = 0;
  std::size_t ticks = 0;
  double frames_per_s = 0;         // render (sim side) + process (executive), per frame
  double render_median_us = 0;     // physics step + render, wall
  double physics_only_median_us = 0;  // of which physics steps, events, polls
  double camera_only_median_us = 0;   // of which the camera render
  double reference_median_us = 0;     // baseline: OpenCV warpPerspective view of the same pose
  double tick_cpu_median_us = 0;   // executive tick, thread CPU time
  double tick_cpu_p99_us = 0;
  double tick_cpu_max_us = 0;
  double touch_median_us = 0;      // baseline: read every pixel of the frame once
  std::uint64_t overruns = 0;
  int runs = 0;
};

Result measure(const route::RouteMap& map, int width, int height, std::size_t min_ticks) {
  Result r;
  r.width = width;
  r.height = height;
  std::vector<double> render_us, tick_us, touch_us, physics_us, camera_us, reference_us;
  double total_wall_us = 0;
  const std::vector<route::Action> plan = {route::Action::GoAhead, route::Action::TurnLeft,
                                           route::Action::GoAhead, route::Action::GoAhead};
  auto frame = std::make_unique<std::uint8_t[]>(control::kMaxFrameBytes);
  volatile std::uint32_t sink = 0;
  while (tick_us.size() < min_ticks) {
    sim::SimConfig cfg;
    cfg.seed = static_cast<std::uint64_t>(r.runs + 1);
    cfg.camera.geometry.width_px = width;
    cfg.camera.geometry.height_px = height;
    sim::Sim sim(sim::World(map), cfg);
    const route::State start{3, 3, route::Dir::S};
    sim.place_robot(start);
    sim::SimHardwarePort port(sim);
    std::string error;
    auto source = control::OfflineActionSource::build(map, start, plan, &error);
    control::Executive exec(port, *source, std::span(frame.get(), control::kMaxFrameBytes));
    exec.set_present_state(start);
    std::uint64_t t_us = 0;
    std::vector<std::uint8_t> reference(sim.frame().size());
    while (!exec.finished() && exec.stats().ticks < 4000) {
      const sim::SimTiming before = sim.timing();
      const double w0 = wall_us();
      port.wait_until_us(t_us);
      const double w1 = wall_us();
      physics_us.push_back(static_cast<double>(sim.timing().physics_us - before.physics_us));
      camera_us.push_back(static_cast<double>(sim.timing().render_us - before.render_us));
      const double c0 = thread_cpu_us();
      exec.tick();
      const double c1 = thread_cpu_us();
      const double w2 = wall_us();
      render_us.push_back(w1 - w0);
      tick_us.push_back(c1 - c0);
      total_wall_us += w2 - w0;
      // Baseline, outside the timed cycle: OpenCV's view of the same pose.
      const double r0 = wall_us();
      camera::render_reference_view(cfg.camera, sim.world().floor(), sim.true_pose(), reference);
      reference_us.push_back(wall_us() - r0);
      // Baseline: one pass over the frame the executive just read.
      const double b0 = thread_cpu_us();
      std::uint32_t sum = 0;
      for (std::size_t i = 0, n = static_cast<std::size_t>(width) * height; i < n; ++i) sum += frame[i];
      sink = sink + sum;
      touch_us.push_back(thread_cpu_us() - b0);
      t_us += 50'000;
    }
    r.overruns += exec.stats().overruns;
    ++r.runs;
  }
  r.ticks = tick_us.size();
  r.frames_per_s = r.ticks / (total_wall_us * 1e-6);
  r.render_median_us = percentile(render_us, 0.5);
  r.physics_only_median_us = percentile(physics_us, 0.5);
  r.camera_only_median_us = percentile(camera_us, 0.5);
  r.reference_median_us = percentile(reference_us, 0.5);
  r.tick_cpu_median_us = percentile(tick_us, 0.5);
  r.tick_cpu_p99_us = percentile(tick_us, 0.99);
  r.tick_cpu_max_us = percentile(tick_us, 1.0);
  r.touch_median_us = percentile(touch_us, 0.5);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out_path = "control_host_bench.txt";
  std::size_t min_ticks = 3000;
  CLI::App app{"", "control_host_bench"};
  cli::configure(app,
                 "usage: control_host_bench [--out FILE] [--ticks N]\n"
                 "  Measures frames rendered+processed per second (64x48, 160x120) and the\n"
                 "  executive's CPU time per tick (median, p99) against the 50 ms tick budget.\n",
                 "");
  app.add_option("--out", out_path, "results file (default control_host_bench.txt)")->type_name("FILE");
  cli::add_converted(app, "--ticks", min_ticks, cli::number_form<std::size_t>("N", "an unsigned integer"),
                     "executive ticks measured at least (default 3000)");
  if (const auto status = cli::parse(app, argc, argv, 1)) return *status;
  auto loaded = route::RouteMap::load(std::string(RIG_MAPS_DIR) + "/etl1975.map");
  if (auto* e = std::get_if<route::MapError>(&loaded)) {
    std::fprintf(stderr, "control_host_bench: %s\n", e->to_string().c_str());
    return 1;
  }
  const route::RouteMap& map = std::get<route::RouteMap>(loaded);
  std::ostringstream t;
  const double budget_us = 50'000.0;
  t << "# control_host_bench: lockstep runs of the §3.1 sequence on maps/etl1975.map\n"
    << "# tick budget " << budget_us << " us (20 Hz); sizeof(Executive) = " << sizeof(control::Executive)
    << " bytes (budget " << control::Executive::kStateBudgetBytes << ")\n"
    << "# frames/s = ticks / wall time of (sim physics + render + executive tick)\n"
    << "# tick CPU = executive tick, thread CPU time; baseline = one pass summing the frame's pixels\n";
  char line[400];
  std::snprintf(line, sizeof line, "%-9s %6s %5s %10s %12s %12s %12s %12s %12s %10s %9s\n", "camera",
                "ticks", "runs", "frames/s", "render_med", "tick_med", "tick_p99", "tick_max",
                "baseline", "p99/budget", "overruns");
  t << line;
  std::snprintf(line, sizeof line, "%-9s %6s %5s %10s %12s %12s %12s %12s %12s %10s %9s\n", "", "", "",
                "", "[us wall]", "[us cpu]", "[us cpu]", "[us cpu]", "[us cpu]", "[%]", "");
  t << line;
  std::vector<Result> results;
  for (auto [w, h] : {std::pair{64, 48}, std::pair{160, 120}}) {
    const Result r = measure(map, w, h, min_ticks);
    std::snprintf(line, sizeof line, "%-9s %6zu %5d %10.0f %12.1f %12.1f %12.1f %12.1f %12.2f %10.3f %9llu\n",
                  (std::to_string(w) + "x" + std::to_string(h)).c_str(), r.ticks, r.runs, r.frames_per_s,
                  r.render_median_us, r.tick_cpu_median_us, r.tick_cpu_p99_us, r.tick_cpu_max_us,
                  r.touch_median_us, 100.0 * r.tick_cpu_p99_us / budget_us,
                  static_cast<unsigned long long>(r.overruns));
    t << line;
    results.push_back(r);
  }
  t << "# the simulator's side of a tick, split [us wall, median]; baseline = the same view\n"
    << "# rendered by OpenCV (warpPerspective at 2x + INTER_AREA, no noise), the renderer until issue 17\n";
  std::snprintf(line, sizeof line, "%-9s %12s %12s %14s %10s\n", "camera", "physics", "render",
                "baseline_ocv", "speedup");
  t << line;
  for (const Result& r : results) {
    std::snprintf(line, sizeof line, "%-9s %12.1f %12.1f %14.1f %9.2fx\n",
                  (std::to_string(r.width) + "x" + std::to_string(r.height)).c_str(), r.physics_only_median_us,
                  r.camera_only_median_us, r.reference_median_us,
                  r.camera_only_median_us > 0 ? r.reference_median_us / r.camera_only_median_us : 0.0);
    t << line;
  }
  std::cout << t.str();
  std::ofstream out(out_path);
  out << t.str();
  if (!out) {
    std::fprintf(stderr, "control_host_bench: cannot write %s\n", out_path.c_str());
    return 1;
  }
  std::fprintf(stderr, "control_host_bench: wrote %s\n", out_path.c_str());
  return 0;
}
