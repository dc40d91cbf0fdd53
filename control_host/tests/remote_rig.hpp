// Test fixture: the robot process's side of the hardware port (Sim, SimHardwarePort,
// PortServer) served from a thread of the test, and the control host's side
// (RemoteHardwarePort, an offline action source, the executive), as `robot` and
// `control_host serve` wire them, without CAN.
#pragma once

#include <unistd.h>

#include <atomic>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "control_host/remote_port.hpp"
#include "control_host/tests/rig_fixture.hpp"
#include "firmware_sim/port_server.hpp"

namespace rig::control::testing {

// A robot named uniquely per process and instance, so tests may run in parallel.
inline std::string unique_robot_name() {
  static int n = 0;
  return "test-" + std::to_string(::getpid()) + "-" + std::to_string(++n);
}

struct RobotThread {
  route::RouteMap map = etl_map();
  std::string name = unique_robot_name();
  std::unique_ptr<sim::Sim> sim;
  std::unique_ptr<sim::SimHardwarePort> port;
  std::optional<sim::PortServer> server;
  std::atomic<bool> stop{false};
  std::thread thread;

  // `tell_lockstep`: whether the server tells the client its clock is lockstep (the port
  // is lockstep either way); false makes the client use the single ops.
  RobotThread(route::State start, const RigOptions& o, bool tell_lockstep) {
    sim = make_sim(map, start, o);
    port = std::make_unique<sim::SimHardwarePort>(*sim);
    std::string error;
    auto opened = sim::PortServer::open(name, *port, tell_lockstep, &error);
    EXPECT_TRUE(opened) << error;
    if (opened) server.emplace(std::move(*opened));
    if (server) thread = std::thread([this] { server->serve([this] { return stop.load(); }); });
  }
  ~RobotThread() { join(); }
  void join() {
    stop = true;
    if (thread.joinable()) thread.join();
  }
};

struct RemoteRig {
  route::RouteMap map = etl_map();
  std::optional<RemoteHardwarePort> port;
  std::unique_ptr<OfflineActionSource> source;
  std::unique_ptr<std::uint8_t[]> frame = std::make_unique<std::uint8_t[]>(kMaxFrameBytes);
  std::unique_ptr<Executive> exec;

  RemoteRig(const std::string& robot, route::State start, const std::vector<route::Action>& list,
            const RigOptions& o = {}) {
    std::string error;
    auto connected = RemoteHardwarePort::connect(robot, 5'000, &error);
    EXPECT_TRUE(connected) << error;
    if (!connected) return;
    port.emplace(std::move(*connected));
    port->bind_frame_buffer(std::span(frame.get(), kMaxFrameBytes));
    auto src = OfflineActionSource::build(map, start, list, &error);
    EXPECT_TRUE(src) << error;
    source = std::make_unique<OfflineActionSource>(std::move(*src));
    exec = std::make_unique<Executive>(*port, *source, std::span(frame.get(), kMaxFrameBytes), o.exec);
    EXPECT_TRUE(exec->ready()) << exec->config_error();
    exec->set_present_state(start);
  }
  const std::vector<ActionOutcome>& outcomes() const { return source->outcomes(); }
};

}  // namespace rig::control::testing
