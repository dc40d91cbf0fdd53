#include "tools/link_print.hpp"

#include <cstdio>
#include <variant>

namespace rig::tools {

using namespace rig::link;

std::string format_link_event(const LinkEvent& e) {
  const char* kind = e.kind == LinkEvent::Kind::LinkUp     ? "link-up"
                     : e.kind == LinkEvent::Kind::LinkDown ? "link-down"
                                                           : "peer-restarted";
  std::string s = std::string(kind) + " peer-epoch=" + std::to_string(e.peer_epoch);
  if (e.kind == LinkEvent::Kind::PeerRestarted) {
    s += " discarded=" + std::to_string(e.discarded_messages);
  }
  return s;
}

std::string format_app_message(const AppMessage& m) {
  std::string s(msg_type_name(type_of(m)));
  std::visit(
      [&](const auto& v) {
        if constexpr (requires { v.action_id; }) s += " aid=" + std::to_string(v.action_id);
        if constexpr (requires { v.first_action_id; }) {
          s += " first=" + std::to_string(v.first_action_id);
        }
      },
      m);
  return s;
}

}  // namespace rig::tools
