// fleet_report: the run report of `planning_host fleet-serve --report FILE` (JSON, read by
// tests/e2e/check_fleet.py): the outcome, the fleet's counters, and per robot its name,
// node, goal, where it is, its reports and its link's counters.
#pragma once

#include <string>

#include "link/fleet_link.hpp"
#include "planning_host/fleet/fleet_serve.hpp"

namespace rig::planning::fleet {

// outcome: goal, left, unreachable, timeout or stopped. elapsed_s: the run's wall time [s].
std::string fleet_report_json(const char* outcome, const FleetServer& fleet, const link::FleetSessions& link,
                              bool authenticated, double elapsed_s);

}  // namespace rig::planning::fleet
