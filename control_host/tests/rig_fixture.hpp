// Test fixture: the etl1975 map, a simulated world with truth edits, a lockstep port, an
// offline action source and the executive, wired as control_host run wires them.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "control_host/executive.hpp"
#include "control_host/offline_action_source.hpp"
#include "firmware_sim/sim.hpp"
#include "route/route_map.hpp"

namespace rig::control::testing {

inline route::RouteMap etl_map() {
  auto r = route::RouteMap::load(std::string(RIG_MAPS_DIR) + "/etl1975.map");
  if (auto* e = std::get_if<route::MapError>(&r)) ADD_FAILURE() << e->to_string();
  return std::get<route::RouteMap>(r);
}

inline std::vector<route::Action> actions(std::initializer_list<route::Action> a) { return a; }

struct RigOptions {
  std::uint64_t seed = 1;
  bool noise = true;
  std::vector<std::string> world_edits;  // World commands, e.g. "block 7 9"
  ExecutiveConfig exec;
  int camera_width = 64, camera_height = 48;
  sim::WorldLook look;
  double exposure_s = 0.0;       // camera motion blur
  double noise_sigma_grey = 5.0;
};

// The simulated robot as the fixture builds it: the map's world with o's edits, o's seed,
// noise and camera, standing on `start`.
inline std::unique_ptr<sim::Sim> make_sim(const route::RouteMap& map, route::State start,
                                          const RigOptions& o) {
  sim::World world(map, o.look);
  for (const std::string& e : o.world_edits) {
    const auto r = world.apply(e);
    EXPECT_TRUE(r.ok) << e << ": " << r.message;
  }
  sim::SimConfig cfg;
  cfg.seed = o.seed;
  cfg.drive.noise = o.noise;
  cfg.camera.noise_sigma_grey = o.noise ? o.noise_sigma_grey : 0.0;
  cfg.camera.exposure_s = o.exposure_s;
  cfg.camera.geometry.width_px = o.camera_width;
  cfg.camera.geometry.height_px = o.camera_height;
  auto sim = std::make_unique<sim::Sim>(std::move(world), cfg);
  sim->place_robot(start);
  return sim;
}

struct Rig {
  route::RouteMap map = etl_map();
  std::unique_ptr<sim::Sim> sim;
  std::unique_ptr<sim::SimHardwarePort> port;
  std::unique_ptr<OfflineActionSource> source;
  std::unique_ptr<std::uint8_t[]> frame = std::make_unique<std::uint8_t[]>(kMaxFrameBytes);
  std::unique_ptr<Executive> exec;

  Rig(route::State start, const std::vector<route::Action>& list, const RigOptions& o = {}) {
    sim = make_sim(map, start, o);
    port = std::make_unique<sim::SimHardwarePort>(*sim);
    std::string error;
    auto src = OfflineActionSource::build(map, start, list, &error);
    EXPECT_TRUE(src) << error;
    source = std::make_unique<OfflineActionSource>(std::move(*src));
    exec = std::make_unique<Executive>(*port, *source, std::span(frame.get(), kMaxFrameBytes), o.exec);
    EXPECT_TRUE(exec->ready()) << exec->config_error();
    exec->set_present_state(start);
  }

  // Runs to the end (at most 10 simulated minutes).
  void run() { exec->run(static_cast<std::uint64_t>(600 * exec->config().tick_hz)); }

  const std::vector<ActionOutcome>& outcomes() const { return source->outcomes(); }
  // True pose in map cell units (x east, y south) and heading [deg].
  double true_x_cells() const { return sim->true_pose().x_m / route::kCellPitch_m; }
  double true_y_cells() const { return -sim->true_pose().y_m / route::kCellPitch_m; }
  double true_heading_deg() const { return sim->true_pose().theta_rad * 180.0 / 3.14159265358979323846; }
};

// Smallest difference between two headings [deg].
inline double heading_error_deg(double a, double b) {
  return std::fabs(std::remainder(a - b, 360.0));
}

inline double dir_deg(route::Dir d) {
  switch (d) {
    case route::Dir::E: return 0;
    case route::Dir::N: return 90;
    case route::Dir::W: return 180;
    case route::Dir::S: return -90;
  }
  return 0;
}

}  // namespace rig::control::testing
