#include "link/host_link.hpp"

#include "link/candump_log.hpp"

namespace rig::link {

SocketCanOptions HostLink::options(const std::string& interface, Role role, std::uint8_t node) {
  SocketCanOptions o;
  o.interface = interface;
  o.filters = {to_id_filter(role == Role::Planner ? kPlannerRxFilter : control_host_rx_filter(node))};
  return o;
}

LinkConfig HostLink::config(Role role, std::uint8_t node) {
  LinkConfig c;
  c.role = role;
  c.control_host_node = node;
  c.local_epoch = epoch_from_clock(realtime_now_us());
  return c;
}

HostLink::HostLink(const std::string& interface, Role role, std::uint8_t node, LinkListener& listener)
    : transport_(options(interface, role, node)), endpoint_(transport_, listener, config(role, node)) {
  endpoint_.set_status(NodeStatus::Ready);
  loop_.add(endpoint_, transport_);
}

}  // namespace rig::link
