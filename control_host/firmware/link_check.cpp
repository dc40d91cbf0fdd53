#include "control_host/firmware/link_check.hpp"

namespace rig::firmware {

namespace {
constexpr std::uint8_t kWant = 4;  // actions asked for at a time
}

void LinkCheck::queue(const link::AppMessage& m) {
  if (!outbox_.full()) outbox_.push_back(m);  // bounded by ready_for_message()
}

void LinkCheck::on_link_event(const link::LinkEvent& e) {
  if (e.kind == link::LinkEvent::Kind::LinkUp) {
    ++stats_.link_ups;
    queue(link::ActionRequestMsg{kWant, kWant});
  }
  if (e.kind == link::LinkEvent::Kind::PeerRestarted) ++stats_.restarts;
}

void LinkCheck::on_message(const link::AppMessage& m) {
  const auto* a = std::get_if<link::ActionAssignMsg>(&m);
  if (a == nullptr) return;
  ++stats_.assigns;
  if (have_id_ && a->action_id != ((last_id_ + 1) % link::kActionIdModulus)) ++stats_.out_of_order;
  have_id_ = true;
  last_id_ = a->action_id;
  link::ExecReportMsg r;
  r.action_id = a->action_id;
  r.heading = a->state.dir;
  queue(r);
  if (stats_.assigns % kWant == 0) queue(link::ActionRequestMsg{kWant, kWant});
}

void LinkCheck::pump(std::uint64_t now_us) {
  while (endpoint_ != nullptr && !outbox_.empty()) {
    const link::SendStatus s = endpoint_->send(outbox_.front(), now_us);
    if (s == link::SendStatus::WindowFull) return;
    if (s == link::SendStatus::Accepted) {
      if (std::holds_alternative<link::ExecReportMsg>(outbox_.front())) ++stats_.reports;
      if (std::holds_alternative<link::ActionRequestMsg>(outbox_.front())) ++stats_.requests;
    }
    outbox_.pop_front();
  }
}

}  // namespace rig::firmware
