// serve_report: the run report of `planning_host serve --report FILE` (JSON, read by
// tests/e2e/check_run.py and tools/demo): the outcome, goal and present state, the link
// server's counters, the history findings, the socket's and the session's counters and
// every planner action id with its wire id.
#pragma once

#include <string>

#include "link/session.hpp"
#include "link/socketcan_transport.hpp"
#include "planning_host/link_server.hpp"
#include "planning_host/planner.hpp"

namespace rig::planning {

// outcome: goal, unreachable, quit, timeout or stopped. elapsed_s: the run's wall time [s].
std::string serve_report_json(const char* outcome, const Planner& planner, const PlannerLinkServer& server,
                              const link::SessionSnapshot& session, const link::SocketCanCounters& transport,
                              double elapsed_s);

}  // namespace rig::planning
