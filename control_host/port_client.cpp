#include "control_host/port_client.hpp"

#include <algorithm>
#include <cstring>

namespace rig::control {

bool PortClient::call(const PortRequest& req, PortReply& reply, std::span<std::uint8_t> after,
                      std::size_t* after_bytes, bool serve_while_waiting,
                      std::span<const std::uint8_t> payload) {
  if (broken_) return false;
  ++stats_.requests;
  std::size_t got = 0;
  if (!transfer(req, payload, reply, after, &got, serve_while_waiting) || reply.op != req.op) {
    broken_ = true;
    return false;
  }
  if (after_bytes) *after_bytes = got;
  return true;
}

void PortClient::note_round_trip(std::uint64_t us) {
  stats_.round_trip_us += us;
  stats_.max_round_trip_us = std::max(stats_.max_round_trip_us, us);
}

bool PortClient::hello(std::uint32_t* wrong_version) {
  PortRequest req;
  req.op = PortOp::Hello;
  PortReply reply;
  reply.version = 0;
  const bool answered = call(req, reply);
  if (!answered || reply.version != kPortWireVersion || reply.request_size != sizeof(PortRequest) ||
      reply.reply_size != sizeof(PortReply)) {
    if (wrong_version) *wrong_version = answered ? reply.version : 0;
    broken_ = true;
    return false;
  }
  body_ = reply.body;
  lockstep_ = (reply.flags & kReplyLockstep) != 0;
  shared_clock_ = (reply.flags & kReplySharedClock) != 0;
  return true;
}

bool PortClient::nv_read(std::span<std::uint8_t, kPortNvBytes> out) {
  PortRequest req;
  req.op = PortOp::NvRead;
  PortReply reply;
  std::size_t got = 0;
  return call(req, reply, out, &got) && reply.ok && got == kPortNvBytes;
}

bool PortClient::nv_write(std::size_t offset, std::span<const std::uint8_t> bytes) {
  if (bytes.empty() || offset > kPortNvBytes || bytes.size() > kPortNvBytes - offset) return false;
  PortRequest req;
  req.op = PortOp::NvWrite;
  req.t_us = offset;
  req.max_frame_bytes = static_cast<std::uint32_t>(bytes.size());
  PortReply reply;
  return call(req, reply, {}, nullptr, false, bytes) && reply.ok;
}

bool PortClient::read_camera_frame(std::span<std::uint8_t> buffer, FrameInfo& info) {
  if (have_step_ && !frame_buffer_.empty()) {
    // The Step brought the frame into frame_buffer_.
    if (broken_ || !step_has_frame_) return false;
    const std::size_t bytes =
        static_cast<std::size_t>(step_frame_.width_px) * static_cast<std::size_t>(step_frame_.height_px);
    if (buffer.size() < bytes) return false;
    if (buffer.data() != frame_buffer_.data()) std::memcpy(buffer.data(), frame_buffer_.data(), bytes);
    info = step_frame_;
    return true;
  }
  PortRequest req;
  req.op = PortOp::ReadFrame;
  req.max_frame_bytes = static_cast<std::uint32_t>(buffer.size());
  PortReply reply;
  if (!call(req, reply, buffer) || !reply.ok) return false;
  info = reply.frame;
  return true;
}

EncoderCounts PortClient::read_encoders() {
  if (have_step_) return last_encoders_;  // latched by the Step
  PortRequest req;
  req.op = PortOp::ReadEncoders;
  PortReply reply;
  if (call(req, reply)) last_encoders_ = reply.encoders;
  return last_encoders_;
}

void PortClient::set_wheel_command(const WheelCommand& command) {
  if (lockstep_) {
    pending_wheels_ = command;  // goes with the next Step, before its wait
    return;
  }
  PortRequest req;
  req.op = PortOp::SetWheels;
  req.wheels = command;
  PortReply reply;
  call(req, reply);
}

std::uint64_t PortClient::now_us() {
  if (have_step_) return step_t_us_;  // a lockstep clock stands still between Steps
  PortRequest req;
  req.op = PortOp::Now;
  PortReply reply;
  return call(req, reply) ? reply.t_us : 0;
}

void PortClient::wait_until_us(std::uint64_t t_us) {
  PortRequest req;
  PortReply reply;
  if (!lockstep_) {
    req.op = PortOp::WaitUntil;
    req.t_us = t_us;
    call(req, reply, {}, nullptr, /*serve_while_waiting=*/true);
    return;
  }
  req.op = PortOp::Step;
  req.t_us = t_us;
  req.wheels = pending_wheels_;
  req.probe_count = static_cast<std::uint32_t>(pending_probes_count_);
  for (std::size_t i = 0; i < pending_probes_count_; ++i) req.probes[i] = pending_probes_[i];
  pending_probes_count_ = 0;
  req.max_frame_bytes = static_cast<std::uint32_t>(frame_buffer_.size());
  std::size_t pixel_bytes = 0;
  ++stats_.steps;
  if (!call(req, reply, frame_buffer_, &pixel_bytes, /*serve_while_waiting=*/true) || !reply.ok) {
    broken_ = true;  // a robot that refuses Step is not one to drive
    step_has_frame_ = false;
    return;
  }
  have_step_ = true;
  step_t_us_ = reply.t_us;
  last_encoders_ = reply.encoders;
  step_frame_ = reply.frame;
  step_has_frame_ = (reply.flags & kReplyFrame) != 0 &&
                    pixel_bytes == static_cast<std::size_t>(reply.frame.width_px) *
                                       static_cast<std::size_t>(reply.frame.height_px);
}

void PortClient::flush() {
  if (!lockstep_) return;
  for (std::size_t i = 0; i < pending_probes_count_; ++i) send_probe(pending_probes_[i]);
  pending_probes_count_ = 0;
  PortRequest req;
  req.op = PortOp::SetWheels;
  req.wheels = pending_wheels_;
  PortReply reply;
  call(req, reply);
}

void PortClient::send_probe(const PortProbe& p) {
  PortRequest req;
  req.op = PortOp::Probe;
  req.probe_event = p.event;
  req.action_id = p.action_id;
  req.action = p.action;
  req.probe_ok = p.ok;
  PortReply reply;
  call(req, reply);
}

void PortClient::probe(ProbeEvent event, std::uint16_t action_id, route::Action action,
                               bool ok) {
  const PortProbe p{.event = static_cast<std::uint8_t>(event),
                    .action = static_cast<std::uint8_t>(action),
                    .ok = static_cast<std::uint8_t>(ok ? 1 : 0),
                    .reserved = 0,
                    .action_id = action_id};
  if (!lockstep_) return send_probe(p);
  if (pending_probes_count_ == pending_probes_.size()) {
    // More than a Step carries: the oldest go now, in order (the clock has not moved since
    // they were made, so they land at the same moment).
    for (std::size_t i = 0; i < pending_probes_count_; ++i) send_probe(pending_probes_[i]);
    pending_probes_count_ = 0;
  }
  pending_probes_[pending_probes_count_++] = p;
}

}  // namespace rig::control
