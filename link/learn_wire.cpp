#include "link/learn_wire.hpp"

#include <cstring>

namespace rig::link {

namespace {

void put32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint32_t get32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}
std::string_view text_at(std::span<const std::uint8_t> bytes, std::size_t from, std::size_t len) {
  return {reinterpret_cast<const char*>(bytes.data()) + from, len};
}

}  // namespace

std::size_t encode_learn_assign(const LearnAssign& m, LearnBuffer& out) {
  if (m.action.empty() || m.action.size() > kMaxLearnActionText) return 0;
  put32(out.data(), m.primitive);
  out[4] = static_cast<std::uint8_t>(m.experiment);
  out[5] = static_cast<std::uint8_t>(m.experiment >> 8);
  out[6] = static_cast<std::uint8_t>(m.action.size());
  std::memcpy(out.data() + kLearnAssignHeader, m.action.data(), m.action.size());
  return kLearnAssignHeader + m.action.size();
}

std::size_t encode_learn_report(const LearnReport& m, LearnBuffer& out) {
  if (m.facts.size() > kMaxLearnFactsText) return 0;
  put32(out.data(), m.primitive);
  out[4] = static_cast<std::uint8_t>((m.applied ? 1u : 0u) | (m.from_log ? 2u : 0u));
  out[5] = static_cast<std::uint8_t>(m.facts.size());
  out[6] = static_cast<std::uint8_t>(m.facts.size() >> 8);
  std::memcpy(out.data() + kLearnReportHeader, m.facts.data(), m.facts.size());
  return kLearnReportHeader + m.facts.size();
}

std::string_view decode_learn_assign(std::span<const std::uint8_t> bytes, LearnAssign& out) {
  if (bytes.size() < kLearnAssignHeader + 1) return "LearnAssign shorter than its header and one byte of action";
  out.primitive = get32(bytes.data());
  if (out.primitive == 0) return "LearnAssign primitive 0 (numbers start at 1)";
  out.experiment = static_cast<std::uint16_t>(bytes[4] | (bytes[5] << 8));
  const std::size_t len = bytes[6];
  if (len == 0 || kLearnAssignHeader + len != bytes.size()) return "LearnAssign action length does not match the message";
  out.action = text_at(bytes, kLearnAssignHeader, len);
  return "";
}

std::string_view decode_learn_report(std::span<const std::uint8_t> bytes, LearnReport& out) {
  if (bytes.size() < kLearnReportHeader) return "LearnReport shorter than its header";
  out.primitive = get32(bytes.data());
  if (out.primitive == 0) return "LearnReport primitive 0 (numbers start at 1)";
  if (bytes[4] > 3) return "LearnReport flags has bits beyond applied and from-log";
  out.applied = bytes[4] & 1u;
  out.from_log = bytes[4] & 2u;
  const std::size_t len = static_cast<std::size_t>(bytes[5] | (bytes[6] << 8));
  if (kLearnReportHeader + len != bytes.size()) return "LearnReport facts length does not match the message";
  out.facts = text_at(bytes, kLearnReportHeader, len);
  return "";
}

}  // namespace rig::link
