#include "control_host/link_service.hpp"

#include <algorithm>

#include "util/text_line.hpp"

namespace rig::control {

bool LinkService::between_ticks() {
  const std::uint64_t start = driver_.now_us();
  if (end_us_ != 0) timing_.outside_us += start - end_us_;
  const bool go_on = service(start);
  end_us_ = driver_.now_us();
  timing_.link_us += end_us_ - start;
  if (held_) {
    timing_.held_us += end_us_ - start;
    ++timing_.holds;
  }
  return go_on;
}

void LinkService::serve_link_while_port_waits() {
  const std::uint64_t t0 = driver_.now_us();
  source_.pump(t0);
  driver_.step(0);
  source_.pump(driver_.now_us());
  timing_.port_wait_link_us += driver_.now_us() - t0;
}

void LinkService::step_driver(std::uint64_t max_wait_us) {
  const std::uint64_t t0 = driver_.now_us();
  driver_.step(max_wait_us);
  timing_.link_wait_us += driver_.now_us() - t0;
}

// Once per tick (and at the first call): a held call follows no tick, nothing changed.
void LinkService::write_core() {
  if (!core_ || exec_.stats().ticks == ticks_at_core_write_) return;
  ticks_at_core_write_ = exec_.stats().ticks;
  core_fill_present(image_, exec_);
  core_->write(image_);
}

void LinkService::service_lockstep(std::uint64_t start) {
  source_.pump(start);
  step_driver(0);
  source_.pump(driver_.now_us());
  if (!port_.may_hold_clock() || !exec_.idle() || source_.inbox_size() != 0) return;
  if (port_.has_pending_probes()) port_.flush();
  for (std::uint64_t now = driver_.now_us();
       source_.inbox_size() == 0 && now - start < kHoldSlice_us && !driver_.stop_requested();
       now = driver_.now_us()) {
    step_driver(kHoldSlice_us - (now - start));
    source_.pump(driver_.now_us());
  }
  held_ = source_.inbox_size() == 0;
}

void LinkService::service_real_time(std::uint64_t start) {
  if (last_us_ != 0) {
    const std::uint64_t cycle = start - last_us_;
    cycle_us_ = cycle_us_ == 0 ? cycle : (cycle_us_ * 7 + cycle) / 8;
  }
  last_us_ = start;
  const std::uint64_t budget = cycle_us_ * 6 / 10;
  do {
    const std::uint64_t now = driver_.now_us();
    source_.pump(now);
    const std::uint64_t spent = now - start;
    step_driver(spent < budget ? std::min<std::uint64_t>(budget - spent, 5'000) : 0);
    source_.pump(driver_.now_us());
  } while (driver_.now_us() - start < budget && !driver_.stop_requested());
}

void LinkService::log_status(std::uint64_t start) {
  if (!log_ || start - last_status_us_ < 1'000'000) return;
  last_status_us_ = start;
  const route::State s = exec_.estimated_state();
  const auto& st = exec_.stats();
  const char heading[2] = {route::dir_letter(s.dir), 0};
  util::TextLine t;
  t.str("[ctrl] status: estimate S(").num(s.x).str(",").num(s.y).str(",").str(heading)
      .str("), inbox ").unum(source_.inbox_size()).str(", ok ").unum(st.actions_ok)
      .str(", failed ").unum(st.actions_failed).str(", ticks ").unum(st.ticks)
      .str(", overruns ").unum(st.overruns).str(", max tick ").unum(st.max_work_us)
      .str(" us, mean tick ").unum(st.ticks ? st.total_work_us / st.ticks : 0).str(" us");
  log_->line(t.view());
}

bool LinkService::service(std::uint64_t start) {
  source_.set_present_report(exec_.present_report());
  write_core();
  held_ = false;
  if (port_.lockstep())
    service_lockstep(start);
  else
    service_real_time(start);
  log_status(start);
  return !driver_.stop_requested() && !port_.broken();
}

RestoreResult resume_from_core(const CoreImage& previous, LinkActionSource& source, Executive& exec,
                               HardwarePort& port) {
  const RestoreResult restored = source.restore(previous);
  if (restored == RestoreResult::Rejected) return restored;
  exec.restore_present(core_present_report(previous), previous.pos_x_cells, previous.pos_y_cells,
                       {previous.odo_x_cells, previous.odo_y_cells, previous.odo_theta_rad});
  if (restored == RestoreResult::ResumedInterrupted)
    port.probe(ProbeEvent::ActionEnded, previous.last_started_id,
               static_cast<route::Action>(previous.running_action % route::kActionCount), false);
  return restored;
}

}  // namespace rig::control
