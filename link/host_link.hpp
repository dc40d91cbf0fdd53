// HostLink: one host's end of the data channel as a process runs it — the SocketCAN
// transport on its interface with its role's kernel receive filter, one LinkEndpoint with a
// fresh epoch from the wall clock (a restarted process is a new incarnation), and the
// EndpointLoop that drives them. Both hosts' `serve` commands are built on it.
//
// Memory: fixed at construction (the endpoint's windows, see session.hpp). Not movable:
// the endpoint keeps references to the transport and the listener.
#pragma once

#include <cstdint>
#include <string>

#include "link/endpoint_loop.hpp"
#include "link/session.hpp"
#include "link/socketcan_transport.hpp"

namespace rig::link {

class HostLink {
 public:
  // The planner of the session with control host `node`, or that control host; `listener`
  // must outlive the HostLink. The endpoint reports NodeStatus::Ready. Never throws: check
  // ok(); error() names the interface and the errno text, or the config field refused.
  HostLink(const std::string& interface, Role role, std::uint8_t node, LinkListener& listener);
  bool ok() const { return transport_.is_open() && endpoint_.config_error().empty(); }
  std::string error() const {
    return !transport_.is_open() ? transport_.open_error() : endpoint_.config_error();
  }
  HostLink(const HostLink&) = delete;
  HostLink& operator=(const HostLink&) = delete;

  LinkEndpoint& endpoint() { return endpoint_; }
  EndpointLoop& loop() { return loop_; }
  std::uint16_t epoch() const { return endpoint_.local_epoch(); }
  // The socket's own counters: would-block (a full driver queue), failed sends (controller
  // down), CAN error frames by class, kernel receive drops.
  const SocketCanCounters& transport_counters() const { return transport_.counters(); }

 private:
  static SocketCanOptions options(const std::string& interface, Role role, std::uint8_t node);
  static LinkConfig config(Role role, std::uint8_t node);

  SocketCanTransport transport_;
  LinkEndpoint endpoint_;
  EndpointLoop loop_;
};

}  // namespace rig::link
