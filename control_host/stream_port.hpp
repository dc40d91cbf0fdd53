// StreamHardwarePort: the port wire (PortClient, port_client.hpp) over a serial line — the
// firmware's robot UART, which QEMU connects to the robot process's serial socket
// (hal/port_wire.hpp: each message one frame of magic, length, payload).
//
// Blocking by nature (a round trip waits for the robot), so the owner says what to do
// while it waits (Waiter): serve() — only in the waits that end a tick (Step, WaitUntil),
// where the firmware services its CAN link as the Linux host does (RemoteHardwarePort's
// wait service) — and idle(), in every wait: sleep until the next interrupt, kick the
// watchdog, and give up (false: the robot is gone, the port is then broken) when it has
// waited too long. Portable, no heap: the request goes out from a fixed buffer
// (kOutBytes); the reply lands in the caller's struct and its bytes after it (the camera
// frame, straight into the executive's buffer; the NV RAM's image).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "control_host/port_client.hpp"
#include "util/byte_stream.hpp"

namespace rig::control {

class StreamHardwarePort final : public PortClient {
 public:
  class Waiter {
   public:
    virtual ~Waiter() = default;
    virtual void serve() {}
    virtual bool idle() = 0;  // false: stop waiting, the robot is gone
    // A round trip is about to wait (the owner may start its time-out here).
    virtual void begin() {}
  };

  // [bytes] the longest request on the line: header, request, an NvWrite's bytes.
  static constexpr std::size_t kOutBytes = kPortFrameHeaderBytes + sizeof(PortRequest) + kPortNvBytes;

  // Both must outlive the port.
  StreamHardwarePort(util::ByteStream& line, Waiter& waiter) : line_(line), waiter_(waiter) {}
  // Hello over the line. false: no robot answered (idle() gave up), or it speaks another
  // version (*wrong_version, when given; 0 when nothing came).
  // First drops what the line still holds (the tail of a reply to an earlier incarnation,
  // cut off by its reset), until it has been quiet for kQuietIdles waits.
  bool connect(std::uint32_t* wrong_version = nullptr);
  // Why the last round trip failed ("time-out", "not a frame", ...), or "" if none did.
  const char* last_failure() const { return failure_; }

  static constexpr int kQuietIdles = 50;

 private:
  bool transfer(const PortRequest& req, std::span<const std::uint8_t> payload, PortReply& reply,
                std::span<std::uint8_t> after, std::size_t* after_bytes, bool serve_while_waiting) override;
  // Reads exactly out.size() bytes, waiting as the Waiter says. false: it gave up.
  bool read_exact(std::uint8_t* out, std::size_t n, bool serve);

  bool fail(const char* why) {
    failure_ = why;
    return false;
  }

  util::ByteStream& line_;
  Waiter& waiter_;
  const char* failure_ = "";
  std::array<char, kOutBytes> out_{};
};

}  // namespace rig::control
