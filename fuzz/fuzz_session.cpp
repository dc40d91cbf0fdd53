// fuzz_session: the whole receive path of two LinkEndpoints (planner and control host),
// joined by a channel the input drives: deliver, drop, duplicate, reorder, flip 1..3 bits
// (what virtual CAN lets through), inject arbitrary frames, refuse sends (WouldBlock),
// advance time, send, and hold delivery back (LinkListener::ready_for_message). The ops and
// the invariants are SessionHarness's (session_harness.hpp): exactly once, in order,
// unchanged; counters that add up; no peer restart; liveness after the input.
// Injected frames are those the session must refuse: frames that fail decode_frame, or are
// for another node or the other direction. A well-formed frame of the session is a forgery
// the plain link does not claim to detect (its CRC guards against noise, not an
// adversary): fuzz_session_auth has the attacker, on a keyed link.
#include "fuzz/session_harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  rig::fuzz::FuzzInput in(data, size);
  rig::fuzz::SessionHarness h;
  for (int op = 0; op < 4000 && !in.empty(); ++op) h.op(in.u8(), in);
  h.heal_and_check();
  return 0;
}
