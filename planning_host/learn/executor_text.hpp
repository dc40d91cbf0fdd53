// executor_text: the Executor seam as a line protocol, so the experiments can run on a
// remote arm (the control host over the link) instead of an in-process world.
//
// One request line, one response line (ASCII, no newline inside):
//   "try <primitive>"   e.g. "try liftup(A)", "try release(~B ~C)"  ->  "ok" | "fail"
//   "observe"                                                        ->  "facts (AT B 1) (ON A B)"
//   anything else                                                    ->  "error <reason>"
// The transport is a TextChannel: send a request, get the response or nullopt (no answer).
//
// TextProtocolExecutor counts what it could not use: no answer, or an answer that is not
// one of the above. A try without a usable answer counts as failed (the learner then
// treats it like any failure); an observe without one returns the last good observation.
// Not thread-safe; one outstanding request at a time.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include "planning_host/learn/world.hpp"

namespace rig::learn {

using TextChannel = std::function<std::optional<std::string>(const std::string& request)>;

class TextProtocolExecutor final : public Executor {
 public:
  explicit TextProtocolExecutor(TextChannel channel) : channel_(std::move(channel)) {}
  bool try_primitive(const Primitive& p) override;
  State observe() override;
  int unanswered() const { return unanswered_; }
  int malformed() const { return malformed_; }

 private:
  TextChannel channel_;
  State last_;
  int unanswered_ = 0;
  int malformed_ = 0;
};

// The serving side: answers one request line on `world`.
std::string serve_text_request(BlocksWorld& world, std::string_view request);

}  // namespace rig::learn
