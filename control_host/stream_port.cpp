#include "control_host/stream_port.hpp"

#include <cstring>
#include <string_view>

namespace rig::control {

bool StreamHardwarePort::connect(std::uint32_t* wrong_version) {
  char sink[64];
  waiter_.begin();
  for (int quiet = 0; quiet < kQuietIdles;) {
    if (line_.read(sink) != 0) {
      quiet = 0;
      continue;
    }
    ++quiet;
    if (!waiter_.idle()) break;
  }
  return hello(wrong_version);
}

bool StreamHardwarePort::read_exact(std::uint8_t* out, std::size_t n, bool serve) {
  while (n > 0) {
    const std::size_t got = line_.read({reinterpret_cast<char*>(out), n});
    out += got;
    n -= got;
    if (got != 0 || n == 0) continue;
    if (serve) waiter_.serve();
    if (!waiter_.idle()) return fail("time-out waiting for the robot");
  }
  return true;
}

bool StreamHardwarePort::transfer(const PortRequest& req, std::span<const std::uint8_t> payload,
                                  PortReply& reply, std::span<std::uint8_t> after,
                                  std::size_t* after_bytes, bool serve_while_waiting) {
  const std::size_t payload_bytes = sizeof req + payload.size();
  if (kPortFrameHeaderBytes + payload_bytes > out_.size()) return fail("request too long");
  std::uint8_t header[kPortFrameHeaderBytes];
  port_frame_header(payload_bytes, header);
  std::memcpy(out_.data(), header, sizeof header);
  std::memcpy(out_.data() + sizeof header, &req, sizeof req);
  if (!payload.empty()) std::memcpy(out_.data() + sizeof header + sizeof req, payload.data(), payload.size());
  waiter_.begin();
  line_.write(std::string_view(out_.data(), sizeof header + payload_bytes));
  if (!read_exact(header, sizeof header, serve_while_waiting)) return false;
  const auto length = port_frame_length(header);
  // Out of step, or more than the caller can take: the line is no longer trusted.
  if (!length) return fail("the line is out of step: not a frame");
  if (*length < sizeof reply || *length - sizeof reply > after.size()) return fail("reply of an unexpected length");
  if (!read_exact(reinterpret_cast<std::uint8_t*>(&reply), sizeof reply, false)) return false;
  *after_bytes = *length - sizeof reply;
  return read_exact(after.data(), *after_bytes, false);
}

}  // namespace rig::control
