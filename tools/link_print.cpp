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

std::string format_counters(const LinkCounters& c) {
  auto u = [](std::uint64_t v) { return std::to_string(v); };
  std::string s;
  s += "  frames: sent=" + u(c.frames_sent) + " retransmitted=" + u(c.frames_retransmitted) +
       " received=" + u(c.frames_received) + " tx-would-block=" + u(c.tx_would_block) +
       " tx-failed=" + u(c.tx_failed) + "\n";
  s += "  messages: accepted=" + u(c.messages_accepted) + " delivered=" + u(c.messages_delivered) +
       " large-accepted=" + u(c.large_accepted) + " large-delivered=" + u(c.large_delivered) +
       " duplicates-dropped=" + u(c.duplicates_dropped) + " window-full=" + u(c.window_full) +
       " discarded=" + u(c.messages_discarded) + "\n";
  s += "  acks: sent=" + u(c.acks_sent) + " received=" + u(c.acks_received) +
       "  heartbeats: sent=" + u(c.heartbeats_sent) + " received=" + u(c.heartbeats_received) +
       "  link: up=" + u(c.link_up) + " down=" + u(c.link_down) +
       " peer-restarts=" + u(c.peer_restarts) + "\n";
  std::string dropped;
  for (std::size_t i = 1; i < kFrameErrorCount; ++i) {
    if (c.frame_errors[i] == 0) continue;
    dropped += " " + std::string(frame_error_name(static_cast<FrameError>(i))) + "=" +
               u(c.frame_errors[i]);
  }
  for (std::size_t i = static_cast<std::size_t>(ReassemblyResult::NoStart);
       i < kReassemblyResultCount; ++i) {
    if (c.reassembly[i] == 0) continue;
    dropped += " reassembly-" +
               std::string(reassembly_result_name(static_cast<ReassemblyResult>(i))) + "=" +
               u(c.reassembly[i]);
  }
  s += "  dropped:" + (dropped.empty() ? std::string(" none") : dropped) + "\n";
  return s;
}

}  // namespace rig::tools
