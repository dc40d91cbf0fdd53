// Text for link events, counters and messages, shared by tools/link_demo, tools/bench-link
// and tools/candecode. Allocates strings (tools only, never in a host's steady loop).
#pragma once

#include <string>

#include "link/session.hpp"

namespace rig::tools {

// "link-up peer-epoch=7", "peer-restarted peer-epoch=9 discarded=2"
std::string format_link_event(const link::LinkEvent& e);
// "action-assign aid=17": the message type and its action id where it has one (the full
// field text is describe_frame()'s, per frame).
std::string format_app_message(const link::AppMessage& m);
// Several indented lines: traffic, acks, heartbeats, link events, and every nonzero
// frame-error and reassembly counter by name ("  dropped: bad-crc=3 not-for-me=1").
std::string format_counters(const link::LinkCounters& c);

}  // namespace rig::tools

namespace rig::link {
using tools::format_app_message;
using tools::format_counters;
using tools::format_link_event;
}  // namespace rig::link
