// HostLink: one host's end of the data channel as a process runs it — the SocketCAN
// transport on its interface with its role's kernel receive filter, one LinkEndpoint with a
// fresh epoch from the wall clock (a restarted process is a new incarnation), and the
// EndpointLoop that drives them. Both hosts' `serve` commands are built on it.
// Authenticated mode (PROTOCOL.md §11): given a HostAuth, every frame carries a MAC under
// its key and the epoch comes from the key's epoch counter instead of the clock; the first
// frame that fails its MAC is reported on stderr (once): a peer with another key, or a
// forger on the bus.
//
// Memory: fixed at construction (the endpoint's windows, see session.hpp). Not movable:
// the endpoint keeps references to the transport and the listener.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "link/auth.hpp"
#include "link/endpoint_loop.hpp"
#include "link/relay_listener.hpp"
#include "link/session.hpp"
#include "link/socketcan_transport.hpp"

namespace rig::link {

// The key and this incarnation's epoch, for an authenticated HostLink.
struct HostAuth {
  AuthKey key;
  std::uint16_t epoch = 0;
};
// A host command's --auth-key-file, the one set-up of every command that opens a link:
// an empty key_path is no authentication (out stays nullopt); otherwise loads the key file
// and takes the next epoch from its counter for this role and node (auth_epoch_path).
// nullopt on success, else "--auth-key-file FILE: what is wrong" (never the key).
std::optional<std::string> prepare_host_auth(const std::string& key_path, Role role,
                                             std::uint8_t node, std::optional<HostAuth>& out);

class HostLink {
 public:
  // The planner of the session with control host `node`, or that control host; `listener`
  // must outlive the HostLink. The endpoint reports NodeStatus::Ready. Never throws: check
  // ok(); error() names the interface and the errno text, or the config field refused.
  // fd: CAN FD (PROTOCOL.md §15; the interface's MTU must be 72, and the peer must use it too).
  HostLink(const std::string& interface, Role role, std::uint8_t node, LinkListener& listener,
           const std::optional<HostAuth>& auth = std::nullopt, bool fd = false);
  bool ok() const { return transport_.is_open() && endpoint_.config_error().empty(); }
  std::string error() const {
    return !transport_.is_open() ? transport_.open_error() : std::string(endpoint_.config_error());
  }
  HostLink(const HostLink&) = delete;
  HostLink& operator=(const HostLink&) = delete;

  LinkEndpoint& endpoint() { return endpoint_; }
  const LinkEndpoint& endpoint() const { return endpoint_; }
  EndpointLoop& loop() { return loop_; }
  int fd() const { return transport_.fd(); }  // the socket, pollable (POLLIN: a frame may be read)
  std::uint16_t epoch() const { return endpoint_.local_epoch(); }
  // The socket's own counters: would-block (a full driver queue), failed sends (controller
  // down), CAN error frames by class, kernel receive drops.
  const SocketCanCounters& transport_counters() const { return transport_.counters(); }

 private:
  static SocketCanOptions options(const std::string& interface, Role role, std::uint8_t node, bool fd);
  static LinkConfig config(Role role, std::uint8_t node, const std::optional<HostAuth>& auth, bool fd);

  RelayListener relay_;  // says once on stderr that a MAC failed
  SocketCanTransport transport_;
  LinkEndpoint endpoint_;
  EndpointLoop loop_;
};

}  // namespace rig::link
