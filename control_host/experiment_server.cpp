#include "control_host/experiment_server.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstring>

namespace rig::control {

namespace {

std::uint32_t journal_checksum(const LearnJournalImage& image) {
  const auto* p = reinterpret_cast<const unsigned char*>(&image);
  std::uint32_t h = 2166136261u;
  for (std::size_t i = 0; i < offsetof(LearnJournalImage, checksum); ++i) h = (h ^ p[i]) * 16777619u;
  return h;
}

}  // namespace

ExperimentServer::~ExperimentServer() {
  if (journal_fd_ >= 0) ::close(journal_fd_);
}

std::optional<std::string> ExperimentServer::open_journal(const std::string& path) {
  journal_fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (journal_fd_ < 0) return path + ": " + std::strerror(errno);
  LearnJournalImage image;
  const ssize_t n = ::pread(journal_fd_, &image, sizeof image, 0);
  if (n == 0) return std::nullopt;  // a new journal
  if (n != static_cast<ssize_t>(sizeof image) || image.magic != LearnJournalImage::kMagic ||
      image.version != LearnJournalImage::kVersion || image.size != sizeof image ||
      image.checksum != journal_checksum(image) || image.last_applied > 1)
    return path + ": not a learning journal of this version (or torn); remove it to start a new run";
  last_ = image.last_primitive;
  last_ok_ = image.last_applied != 0;
  resumed_ = true;
  return std::nullopt;
}

void ExperimentServer::attach(link::LinkEndpoint& endpoint, std::function<std::uint64_t()> now_us) {
  endpoint_ = &endpoint;
  now_us_ = std::move(now_us);
}

void ExperimentServer::note(std::uint32_t primitive, bool applied) {
  last_ = primitive;
  last_ok_ = applied;
  if (journal_fd_ < 0) return;
  journal_.last_primitive = primitive;
  journal_.last_applied = applied ? 1 : 0;
  journal_.checksum = journal_checksum(journal_);
  if (::pwrite(journal_fd_, &journal_, sizeof journal_, 0) != static_cast<ssize_t>(sizeof journal_) && log_)
    std::fprintf(log_, "[ctrl] learning journal write failed: %s\n", std::strerror(errno));
}

void ExperimentServer::report(bool from_log, std::string_view facts) {
  report_bytes_ = link::encode_learn_report({last_, last_ok_, from_log, facts}, report_);
  if (report_bytes_ == 0) {  // never a truncated fact list: the planner would learn from it
    ++rejected_;
    if (log_) std::fprintf(log_, "[ctrl] primitive %u: %zu bytes of facts do not fit a LearnReport\n", last_, facts.size());
    pending_ = false;
    return;
  }
  pending_ = true;
  poll();
}

void ExperimentServer::poll() {
  if (!pending_ || endpoint_->large_in_progress()) return;
  pending_ = endpoint_->send_large(link::LargeKind::LearnReport, std::span(report_.data(), report_bytes_),
                                   now_us_()) != link::SendStatus::Accepted;
}

void ExperimentServer::on_large_message(link::LargeKind kind, std::span<const std::uint8_t> bytes) {
  if (kind != link::LargeKind::LearnAssign) return;
  link::LearnAssign a;
  if (const std::string_view why = link::decode_learn_assign(bytes, a); !why.empty()) {
    ++rejected_;
    if (log_) std::fprintf(log_, "[ctrl] LearnAssign dropped: %.*s\n", static_cast<int>(why.size()), why.data());
    return;
  }
  if (a.primitive == last_ && last_ != 0) {  // its report was lost, or the planner restarted
    ++repeats_;
    report(true, arm_.query().facts);
    return;
  }
  if (a.primitive != last_ + 1) {  // an older copy
    ++stale_;
    return;
  }
  const ArmResult r = arm_.apply(a.primitive, a.action);
  switch (r.status) {
    case ArmStatus::Performed:
      ++performed_;
      note(a.primitive, r.applied);
      report(false, r.facts);
      return;
    case ArmStatus::Repeat:  // done by the arm before this incarnation could note it
      ++recovered_;
      note(a.primitive, r.applied);
      report(true, r.facts);
      return;
    default:
      ++rejected_;
      if (log_)
        std::fprintf(log_, "[ctrl] primitive %u %.*s: the arm %s (its last is %u)\n", a.primitive,
                     static_cast<int>(a.action.size()), a.action.data(),
                     r.status == ArmStatus::Unknown ? "knows no such action"
                     : r.status == ArmStatus::Refused ? "refused the number"
                                                      : "cannot be reached",
                     r.last);
  }
}

}  // namespace rig::control
