// World control interface: edit the real world while the robot runs (block or unblock a
// route cell, remove a piece of line, place an obstacle) from another process.
//
// Transport: a Unix datagram socket in the abstract namespace ("\0" + name), so it needs
// no file — the CAN test VM shares the filesystem read-only for sockets. One datagram per
// request: a World command line (world.hpp grammar, at most kMaxRequestBytes); the reply
// is one datagram, "ok" or "ok\n<status text>" or "error: <message>".
//
// The server is polled (non-blocking) by the simulator between physics steps; it never
// blocks the simulation.
#pragma once

#include <functional>
#include <optional>
#include <string>

#include "firmware_sim/world.hpp"

namespace rig::sim {

constexpr std::size_t kMaxRequestBytes = 512;
constexpr std::size_t kMaxReplyBytes = 8192;

class WorldControlServer {
 public:
  // Binds "\0name". On failure returns nullopt and sets *error (e.g. name in use).
  static std::optional<WorldControlServer> open(const std::string& name, std::string* error);
  WorldControlServer(WorldControlServer&& other) noexcept;
  WorldControlServer& operator=(WorldControlServer&& other) noexcept;
  WorldControlServer(const WorldControlServer&) = delete;
  WorldControlServer& operator=(const WorldControlServer&) = delete;
  ~WorldControlServer();

  // Serves every pending request against `world`; returns how many were served.
  int poll(World& world);
  // Waits up to timeout_ms [ms] for a request, then serves every pending one.
  int wait_and_poll(World& world, int timeout_ms);
  // Commands the simulator handles itself (e.g. `release NAME` of a hold): tried before
  // the world's grammar; nullopt passes the command on to World::apply.
  using Intercept = std::function<std::optional<CommandResult>(std::string_view command)>;
  void set_intercept(Intercept intercept) { intercept_ = std::move(intercept); }
  const std::string& name() const { return name_; }

 private:
  WorldControlServer(int fd, std::string name) : fd_(fd), name_(std::move(name)) {}
  int fd_ = -1;
  std::string name_;
  Intercept intercept_;
};

// Client: sends one command to the world named `name` and waits up to timeout_ms for the
// reply. Returns the reply text, or nullopt with *error set (no such world, timeout).
std::optional<std::string> world_request(const std::string& name, const std::string& command,
                                         int timeout_ms, std::string* error);

}  // namespace rig::sim
