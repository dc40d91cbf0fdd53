// describe: one CAN frame -> one readable line, for tools/candecode and test logs.
// Pure and stateless (it cannot know the session, so it reports the tag/seq it sees and
// whether the frame is well-formed, not whether it is current). Allocates the string only.
//
// Examples (exact format: PROTOCOL.md §7):
//   "063 down n3 action-assign tag=1 seq=5 aid=17 go-ahead S(3,3,S)"
//   "213 up   n3 heartbeat epoch=7 peer=12 status=ready"
//   "063 down n3 MALFORMED bad-crc (crc 12, expected 34) 8 bytes 05 11 00 03 00 03 00 12"
#pragma once

#include <string>

#include "link/can_frame.hpp"

namespace rig::link {

std::string describe_frame(const CanFrame& f);

}  // namespace rig::link
