// The board's serial lines as the portable code's ByteStreams (util/byte_stream.hpp): the
// CAN channel's slcan line and the robot's port. Firmware only (board.hpp's drivers).
#pragma once

#include <span>
#include <string_view>

#include "control_host/board/board.hpp"
#include "util/byte_stream.hpp"

namespace rig::firmware {

class CanSerial final : public util::ByteStream {
 public:
  std::size_t read(std::span<char> out) override { return board::can_serial_read(out.data(), out.size()); }
  void write(std::string_view bytes) override { board::can_serial_write(bytes.data(), bytes.size()); }
};

class RobotSerial final : public util::ByteStream {
 public:
  std::size_t read(std::span<char> out) override { return board::robot_serial_read(out.data(), out.size()); }
  void write(std::string_view bytes) override { board::robot_serial_write(bytes.data(), bytes.size()); }
};

}  // namespace rig::firmware
