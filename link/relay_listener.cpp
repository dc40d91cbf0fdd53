#include "link/relay_listener.hpp"

#include <cstdio>

#include "link/describe.hpp"

namespace rig::link {

void RelayListener::on_frame_dropped(const CanFrame& f, FrameError why) {
  if (why == FrameError::BadMac && !warned_) {
    warned_ = true;
    std::fprintf(stderr,
                 "%s: a frame failed authentication (bad-mac): the peer has another key, "
                 "something on the bus forges frames, or a link that reorders frames paired it "
                 "with the wrong MAC; first one: %s\n",
                 who_.c_str(), describe_frame(f).c_str());
  }
  inner_.on_frame_dropped(f, why);
}

}  // namespace rig::link
