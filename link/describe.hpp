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

struct LinkCounters;

std::string describe_frame(const CanFrame& f);

// All counters of an endpoint on one line, errors and reassembly results by name (only the
// non-zero ones), e.g.
//   "sent=120 retx=4 would-block=0 failed=0 received=118 accepted=50 large=1 delivered=50
//    large-delivered=1 dup=3 acks=40/41 hb=12/12 up=1 down=0 restarts=0 discarded=0
//    window-full=0 stale-acks=0 encode-failures=0 auth=0/0 errors: bad-crc=2 not-for-me=1"
//   (auth = Auth frames sent / received frames whose MAC verified, PROTOCOL.md §11)
std::string describe_counters(const LinkCounters& c);

}  // namespace rig::link
