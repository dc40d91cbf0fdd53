#include "link/host_link.hpp"

#include "link/candump_log.hpp"

namespace rig::link {

SocketCanOptions HostLink::options(const std::string& interface, Role role, std::uint8_t node, bool fd) {
  SocketCanOptions o;
  o.fd = fd;
  o.interface = interface;
  o.filters = {to_id_filter(role == Role::Planner ? kPlannerRxFilter : control_host_rx_filter(node))};
  return o;
}

std::optional<std::string> prepare_host_auth(const std::string& key_path, Role role,
                                             std::uint8_t node, std::optional<HostAuth>& out) {
  out.reset();
  if (key_path.empty()) return std::nullopt;
  HostAuth auth;
  auto err = load_auth_key(key_path, auth.key);
  if (!err) err = next_auth_epoch(auth_epoch_path(key_path, role == Role::Planner, node), auth.epoch);
  if (err) return "--auth-key-file " + *err;
  out = auth;
  return std::nullopt;
}

LinkConfig HostLink::config(Role role, std::uint8_t node, const std::optional<HostAuth>& auth, bool fd) {
  LinkConfig c;
  c.fd = fd;
  c.role = role;
  c.control_host_node = node;
  c.local_epoch = auth ? auth->epoch : epoch_from_clock(realtime_now_us());
  // The planning host works on what it is handed (a journal write, a plan search: 30-200 ms
  // in a loaded VM): its Acks leave before that work, or the control host's RTO times the
  // planner instead of the bus and retransmits (PROTOCOL.md §12.4).
  c.ack_before_delivery = role == Role::Planner;
  c.rto_initial_us = kHostRtoInitial_us;
  if (auth) c.auth = auth->key;
  return c;
}

HostLink::HostLink(const std::string& interface, Role role, std::uint8_t node, LinkListener& listener,
                   const std::optional<HostAuth>& auth, bool fd)
    : relay_(listener, "link"), transport_(options(interface, role, node, fd)),
      endpoint_(transport_, relay_, config(role, node, auth, fd)) {
  endpoint_.set_status(NodeStatus::Ready);
  loop_.add(endpoint_, transport_);
}

}  // namespace rig::link
