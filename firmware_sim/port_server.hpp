// PortServer: serves a HardwarePort (normally SimHardwarePort in real time) to one control
// host process at a time over the port_wire protocol (hal/port_wire.hpp).
//
// A control host that disconnects (exits, or is killed) leaves the robot with its wheels
// stopped — the firmware's watchdog, as a motor controller stops without commands — and
// the world running: while no client is connected, serve() keeps advancing the port's
// clock in idle_step_us steps so the world control socket stays answered.
//
// Versions: a version 2 client (kPortWireVersion) may use Step, one round trip per lockstep
// tick; a version 1 client is served with the single ops, as before.
//
// Single-threaded; serve() returns when should_stop() is true (checked between requests).
#pragma once

#include <sys/types.h>

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "hal/port_wire.hpp"

namespace rig::sim {

struct PortServerStats {
  std::uint64_t connections = 0;
  std::uint64_t requests = 0;
  std::uint64_t waits = 0;         // WaitUntil requests (one per tick over the single ops)
  std::uint64_t steps = 0;         // Step requests (one per lockstep tick of a v2 client)
  std::uint64_t bad_requests = 0;  // wrong size or unknown op: answered with ok = 0; a stream
                                   // frame out of step: the connection dropped
  std::uint64_t nv_writes = 0;     // NvWrite requests (the firmware's core memory)
  // Wall time [us] while a client is connected: answering (the port's work, i.e. physics,
  // render and holds, plus the socket I/O) and waiting for the client's next request.
  std::uint64_t answer_us = 0;
  std::uint64_t wait_us = 0;
};

class PortServer {
 public:
  // Binds "\0rig-port-<name>" (datagrams: the Linux control host) and
  // "\0rig-port-serial-<name>" (a framed stream: the firmware's robot UART, connected by
  // QEMU); one client at a time over either. nullopt with *error when the name is taken. `lockstep`:
  // the port's clock moves only in wait_until_us (SimHardwarePort with time scale 0); told
  // to the client at Hello, which may then serve reads from the last Step's reply.
  static std::optional<PortServer> open(const std::string& name, control::HardwarePort& port,
                                        bool lockstep, std::string* error);
  // The port is one of a fleet on one shared lockstep clock (FleetLockstep): told to the
  // client at Hello (kReplySharedClock), so an idle control host keeps ticking.
  void set_shared_clock(bool shared) { shared_clock_ = shared; }
  PortServer(PortServer&& other) noexcept;
  PortServer& operator=(PortServer&&) = delete;
  PortServer(const PortServer&) = delete;
  ~PortServer();

  void serve(const std::function<bool()>& should_stop, std::uint64_t idle_step_us = 50'000);
  // Told when a control host connects (true) and when it has gone (false), from serve().
  void set_client_hook(std::function<void(bool connected)> hook) { client_hook_ = std::move(hook); }
  const PortServerStats& stats() const { return stats_; }

 private:
  PortServer(int fd, int serial_fd, control::HardwarePort& port, bool lockstep)
      : listen_fd_(fd), serial_listen_fd_(serial_fd), port_(&port), lockstep_(lockstep) {}
  // Answers one request; false when the client is gone.
  bool answer(int client, bool stream);
  ssize_t receive(int client, bool stream, control::PortRequest& req);
  bool send(int client, bool stream, const control::PortReply& reply, const std::uint8_t* after,
            std::size_t after_bytes);
  // Reads the newest frame into pixels_ (grown to max_bytes if needed: at the first frame
  // request of a client, not per tick). Returns the pixel bytes, 0 for no frame.
  std::size_t read_frame(std::uint32_t max_bytes, control::FrameInfo& info);

  int listen_fd_ = -1;
  int serial_listen_fd_ = -1;
  control::HardwarePort* port_;
  bool lockstep_ = false;
  bool shared_clock_ = false;
  std::vector<std::uint8_t> pixels_;  // the largest frame a client asked for
  // The port's battery-backed RAM (PortOp::NvRead / NvWrite): kept while this process
  // lives, across control-host connections — the firmware's core memory survives the
  // emulator's kill as a board's battery-backed RAM survives its processor's power cut.
  std::array<std::uint8_t, control::kPortNvBytes> nv_{};
  std::array<std::uint8_t, control::kPortNvBytes> nv_in_{};  // an NvWrite's bytes
  PortServerStats stats_;
  std::function<void(bool)> client_hook_;
};

}  // namespace rig::sim
