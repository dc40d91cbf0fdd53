#include "hal/arm_wire.hpp"

#include <algorithm>
#include <cstring>

namespace rig::control {

namespace {

std::size_t fill(ArmReply& reply, const ArmResult& r) {
  reply = ArmReply{};
  reply.status = r.status;
  reply.applied = r.applied ? 1 : 0;
  reply.last = r.last;
  const std::size_t n = std::min(r.facts.size(), kMaxArmFactsText);
  std::memcpy(reply.facts, r.facts.data(), n);
  reply.facts_length = static_cast<std::uint16_t>(n);
  return kArmReplyHeader + n;
}

}  // namespace

std::size_t serve_arm_request(Manipulator& arm, const ArmRequest& request, std::size_t bytes, ArmReply& reply) {
  std::string_view problem;
  if (bytes != sizeof(ArmRequest)) problem = "arm request has the wrong size";
  else if (request.version != kArmWireVersion) problem = "arm request has another wire version";
  else if (request.op != ArmOp::Apply && request.op != ArmOp::Query) problem = "arm request has an unknown op";
  if (!problem.empty()) return fill(reply, {ArmStatus::Refused, false, 0, problem});
  if (request.op == ArmOp::Query) return fill(reply, arm.query());
  const std::size_t len = std::min<std::size_t>(request.action_length, kMaxArmActionText);
  return fill(reply, arm.apply(request.primitive, std::string_view(request.action, len)));
}

}  // namespace rig::control
