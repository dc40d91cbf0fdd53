// ExperimentServer: the control host's end of learning by experiment (issue 11; PROTOCOL.md
// §13). It takes LearnAssign messages off the link, has the arm (hal/manipulator.hpp)
// perform each numbered primitive exactly once, and answers with a LearnReport carrying
// the arm's facts.
//
// Exactly once: number n is passed to the arm only when it is the last + 1; a repeat of
// the last number (its report was lost, or the planner restarted) is answered from memory
// without moving the arm; older numbers are ignored. With a journal (open_journal) the
// last number and its outcome are rewritten in place after every primitive, so a control
// host killed and started again with the same file carries on; if it was killed after the
// arm acted but before the journal was written, the arm answers the number again as a
// repeat (the arm's own rule) and nothing moves twice.
//
// Memory: fixed (the report buffer, counters); no heap after construction. One thread.
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <optional>
#include <span>
#include <string>

#include "hal/manipulator.hpp"
#include "link/learn_wire.hpp"
#include "link/session.hpp"

namespace rig::control {

// The journal's contents: one fixed-size record, rewritten in place (as CoreImage is).
struct LearnJournalImage {
  static constexpr std::uint32_t kMagic = 0x4C474952;  // "RIGL"
  static constexpr std::uint16_t kVersion = 1;
  std::uint32_t magic = kMagic;
  std::uint16_t version = kVersion;
  std::uint16_t size = sizeof(LearnJournalImage);
  std::uint32_t last_primitive = 0;
  std::uint32_t last_applied = 0;  // 0 or 1
  std::uint32_t checksum = 0;      // FNV-1a over every byte before it
};

class ExperimentServer final : public link::LinkListener {
 public:
  explicit ExperimentServer(Manipulator& arm, std::FILE* log = nullptr) : arm_(arm), log_(log) {}
  ~ExperimentServer() override;
  ExperimentServer(const ExperimentServer&) = delete;
  ExperimentServer& operator=(const ExperimentServer&) = delete;

  // Opens (creating) the journal; a valid record there is resumed from. Returns an error
  // ("path: ...") when the file cannot be opened or holds something that is no journal.
  std::optional<std::string> open_journal(const std::string& path);
  void attach(link::LinkEndpoint& endpoint, std::function<std::uint64_t()> now_us);
  // Sends a report that found no room in the window; call every step.
  void poll();

  std::uint32_t last_primitive() const { return last_; }
  int performed() const { return performed_; }            // the arm moved (or observed) for it
  int repeats_answered() const { return repeats_; }       // answered from memory, the arm untouched
  int recovered_from_arm() const { return recovered_; }   // the arm had it done before a restart
  int stale_ignored() const { return stale_; }
  int rejected() const { return rejected_; }              // malformed, unknown action, arm refused or gone
  bool resumed() const { return resumed_; }

  void on_message(const link::AppMessage&) override {}
  void on_large_message(link::LargeKind kind, std::span<const std::uint8_t> bytes) override;
  void on_link_event(const link::LinkEvent&) override {}

 private:
  void report(bool from_log, std::string_view facts);
  void note(std::uint32_t primitive, bool applied);

  Manipulator& arm_;
  std::FILE* log_;
  link::LinkEndpoint* endpoint_ = nullptr;
  std::function<std::uint64_t()> now_us_;
  std::uint32_t last_ = 0;
  bool last_ok_ = false;
  int journal_fd_ = -1;
  LearnJournalImage journal_;
  link::LearnBuffer report_;
  std::size_t report_bytes_ = 0;
  bool pending_ = false;  // report_ waits for room in the window
  bool resumed_ = false;
  int performed_ = 0, repeats_ = 0, recovered_ = 0, stale_ = 0, rejected_ = 0;
};

}  // namespace rig::control
